"""`geoskill demos --skill NAME [--seed N] --out FILE.npz`: record a robot skill's demonstrations.

Bad input (unknown skill, a skill without robot demos, a bad YAML value, a negative seed, an
`--out` that is not a writable `.npz` path) gets one line on stderr naming the argument or file and
the reason, exit code 2, and no output file. On success the dataset is written with
`model.dataset.save_dataset` and one line gives the number of demos, rows and the worst figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser

EXIT_UNCLEAN = 1  # a demo stayed unclean after every allowed attempt


def demos_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="geoskill demos",
        description="Record a robot skill's demonstrations in MuJoCo (100 Hz TCP poses).",
    )
    p.add_argument(
        "--skill", required=True, help="skill name (configs/skills/NAME.yaml) or YAML file"
    )
    p.add_argument("--seed", type=int, default=0, help="varies every demo (default 0)")
    p.add_argument("--out", type=Path, required=True, help="dataset file to write (.npz)")
    p.add_argument(
        "--robot", type=Path, default=None, help="robot YAML (default: configs/robots/panda.yaml)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _check_out(out: Path) -> str | None:
    if out.suffix != ".npz":
        return f"--out: {out}: must end in .npz"
    if out.is_dir():
        return f"--out: {out}: is a directory"
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"--out: {out}: {parent} is not a directory"
            break
    return None


def demos_main(argv: list[str] | None = None) -> int:
    """Run `geoskill demos`; returns the exit code."""
    try:
        args = demos_parser().parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one line
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    from app.record_demos import DemoRecordingError, record_skill_detailed
    from controller.robot_config import load_robot_config
    from model.config_io import ConfigError
    from model.dataset import DatasetError, save_dataset
    from model.skill_config import load_skill

    def fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
        print(f"geoskill demos: error: {message}", file=sys.stderr)
        return code

    if args.seed < 0:
        return fail(f"--seed: must be a non-negative integer (got {args.seed})")
    bad_out = _check_out(args.out)
    if bad_out:
        return fail(bad_out)
    try:
        skill = load_skill(args.skill)
        cfg = load_robot_config(args.robot)
        rec = record_skill_detailed(skill, cfg, args.seed, progress=not args.quiet)
    except ConfigError as exc:
        return fail(str(exc))
    except DemoRecordingError as exc:
        return fail(str(exc), EXIT_UNCLEAN)
    try:
        save_dataset(args.out, rec.dataset)
    except (OSError, DatasetError) as exc:
        return fail(f"--out: {args.out}: cannot write ({exc})")
    w = rec.worst()
    held = w["min_held_clearance_m"]
    held_txt = "n/a" if held is None else f"{held * 1e3:.1f} mm"
    print(
        f"{skill.name}: {rec.dataset.n_demos} demos, {len(rec.dataset.demo)} rows (seed "
        f"{args.seed}) -> {args.out}; worst: collisions {w['collisions']}, limit violations "
        f"{w['limit_violations']}, clearance table {w['min_table_clearance_m'] * 1e3:.1f} mm / "
        f"objects {w['min_object_clearance_m'] * 1e3:.1f} mm / held can {held_txt}, joint margin "
        f"{w['min_joint_margin_rad']:.2f} rad, |dq|/limit {w['max_velocity_ratio']:.2f}, "
        f"|tau|/limit {w['max_torque_ratio']:.2f}, tracking {w['tracking_max_m'] * 1e3:.1f} mm, "
        f"redraws {w['redraws']}; {rec.wall_time_s:.1f} s"
    )
    return 0
