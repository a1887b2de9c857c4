"""`geoskill campaign`: a scenario campaign around a shipped skill (app.campaign), or the merge
of several campaigns' tables into one summary."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, output_problem
from model.config_io import ConfigError


def _parser() -> OneLineParser:
    p = OneLineParser(
        prog="geoskill campaign",
        description="Draw N random scenarios around a skill, run each in lock-step, and "
        "summarise (campaign.csv, campaign.json, campaign.png in --out).",
    )
    p.add_argument("--skill", help="a shipped skill (grasp, pour)")
    p.add_argument("--runs", type=int, default=20, help="scenarios to draw and run (default 20)")
    p.add_argument("--seed", type=int, default=0, help="the campaign's seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="a new or empty folder")
    p.add_argument("--workers", type=int, default=2,
                   help="runs at a time on this machine (default 2: both cores)")  # fmt: skip
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run on the Ray cluster at ADDRESS instead (`auto`: the one this "
                   "machine is part of; `local`: a new one here)")  # fmt: skip
    p.add_argument("--merge", type=Path, nargs="+", default=None, metavar="DIR",
                   help="merge these campaign folders' tables into --out, not run")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def campaign_main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    from app import campaign

    try:
        if why := output_problem("--out", args.out, folder=True):
            raise ConfigError(why)
        if args.merge is not None:
            rows = []
            for d in args.merge:
                table = d / "campaign.csv"
                if not table.is_file():
                    raise ConfigError(f"--merge: {d}: no campaign.csv in it")
                rows += campaign.read_table(table)
            args.out.mkdir(parents=True, exist_ok=True)
            summary = campaign.write_outputs(rows, args.out)
            print(json.dumps(summary, indent=2))
            return 0
        if args.skill is None:
            raise ConfigError("--skill: needed (or --merge)")
        if args.runs < 1:
            raise ConfigError(f"--runs: must be at least 1 (got {args.runs})")
        if args.seed < 0:
            raise ConfigError(f"--seed: must be a non-negative integer (got {args.seed})")
        if args.workers < 1:
            raise ConfigError(f"--workers: must be at least 1 (got {args.workers})")
        world = campaign.skill_world(args.skill)
    except ConfigError as exc:
        print(f"geoskill campaign: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        summary = campaign.run_campaign(world, args.runs, args.seed, args.out, args.workers,
                                        args.ray, progress=not args.quiet)  # fmt: skip
    except campaign.CampaignInterruptedError as exc:
        wrote = f"; wrote their table and summary to {args.out}" if exc.done else ""
        print(f"geoskill campaign: {exc}{wrote}", file=sys.stderr)
        return 130
    print(json.dumps(summary, indent=2))
    print(f"wrote {args.out}")
    return 0
