"""Time the training of a skill's VAE on this machine: total, the two phases, and the epoch-time
percentiles of each, against its budget (grasp: at most 5 minutes on 2 cores).

    python bench/train.py [--skill grasp] [--repeats 1] [--budget-s 300] [--json FILE]

Trains exactly as `geoskill train --skill NAME` does (the shipped dataset and config, the
config's seed), without writing a checkpoint. The baseline printed beside each figure is the
budget: the ratio measured / budget must stay below 1.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from model.dataset import load_dataset
from model.skill_config import load_skill
from model.training import format_report, train

PRETRAINED = Path(__file__).resolve().parents[1] / "model" / "pretrained"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", default="grasp")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--budget-s", type=float, default=300.0, help="the time budget (baseline)")
    ap.add_argument("--json", type=str, default=None, help="write the figures to this file")
    args = ap.parse_args()
    skill = load_skill(args.skill)
    ds = load_dataset(PRETRAINED / f"{skill.name}.npz")
    reports = []
    for _ in range(args.repeats):
        _, report = train(ds, skill, progress=False)
        reports.append(report)
        print(format_report(report))
    total = np.array([r["train_time_s"] for r in reports])
    r0 = reports[0]
    print(
        f"\ntraining {skill.name}: {r0['n_rows']} rows (doubled {r0['n_rows_doubled']}), "
        f"{r0['epochs']} + {r0['rbf_epochs']} epochs, {args.repeats} run(s), "
        f"{os.cpu_count()} cores, torch single-threaded"
    )
    print(f"  {'':24s}{'measured':>12s}{'budget':>12s}{'ratio':>8s}")
    print(
        f"  {'total (max of runs) s':24s}{total.max():12.1f}{args.budget_s:12.1f}"
        f"{total.max() / args.budget_s:8.2f}"
    )
    for phase in ("phase1", "phase2"):
        t = np.array([r[f"{phase}_time_s"] for r in reports])
        p50 = np.median([r[f"{phase}_epoch_s_p50"] for r in reports])
        p95 = np.median([r[f"{phase}_epoch_s_p95"] for r in reports])
        print(f"  {phase + ' s':24s}{t.max():12.1f}   epoch p50 {p50:.3f} s, p95 {p95:.3f} s")
    if args.json:
        out = {
            "skill": skill.name,
            "train_time_s_max": float(total.max()),
            "train_time_s_median": float(np.median(total)),
            "budget_s": args.budget_s,
            "ratio_to_budget": float(total.max() / args.budget_s),
            "reports": reports,
        }
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
