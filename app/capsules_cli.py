"""`geoskill capsules`: fit a robot's collision capsules to its meshes (sim.capsule_fit) and print
the YAML block for its robot file, with each capsule's volume against its mesh hull's."""

from __future__ import annotations

import sys
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, output_problem
from controller.robot_description import DESCRIPTIONS


def _parser() -> OneLineParser:
    p = OneLineParser(prog="geoskill capsules",
                      description="Fit one tight collision capsule per arm link and print the "
                      "`capsules:` block of the robot's file.")  # fmt: skip
    p.add_argument("--robot", choices=sorted(DESCRIPTIONS), default="panda",
                   help="whose collision meshes (default: panda)")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, help="also write the block to this file")
    return p


def capsules_main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if args.out is not None and (why := output_problem("--out", args.out)):
        print(f"geoskill capsules: error: {why}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from model.atomic_file import atomic_target
    from sim.capsule_fit import fit_all, yaml_block

    capsules = fit_all(args.robot)
    block = yaml_block(capsules)
    print(block)
    print(f"{'capsule':<12} {'volume [m^3]':>13} {'hull [m^3]':>13} {'ratio':>6}")
    for c in capsules:
        label = c["name"] or c["link"]
        print(f"{label:<12} {c['volume']:13.6e} {c['hull_volume']:13.6e} {c['ratio']:6.3f}")
    if args.out is not None:
        try:
            with atomic_target(args.out, suffix=".yaml") as tmp:
                Path(tmp).write_text(block)
        except OSError as exc:
            print(f"geoskill capsules: error: --out: cannot write {args.out} ({exc})",
                  file=sys.stderr)  # fmt: skip
            return EXIT_BAD_INPUT
        print(f"wrote {args.out}")
    return 0
