"""Real time on two cores: run a geodesic scenario paced to the wall clock, the planner
in its own process, and print the deadline and planner figures, beside a baseline run of the same
scenario without the planner (the straight pose interpolation, the same QP) to show what the
planner process costs the control loop.

    python bench/realtime.py [--scenario pour_dynamic] [--seconds 20] [--repeat N] [--no-pin]
                             [--json FILE]

Goals: control cycles (re-plan poll, control step, MuJoCo step) over 1 ms <= 0.1%, no gap between
control steps over 3 ms (or over 0.5 ms more than the host's own largest gap), the planner
answering >= 300 times a second while obstacles move (it asks again as soon as an answer
arrives: the re-plan's own time bounds the rate).

Before the runs, the host itself is measured the same way: a loop that does nothing but read the
clock, on the control loop's core, for as long as a run. Its largest gap is the longest time the
machine took that core away (another vCPU's turn on a shared host, interrupts): no control loop
on that core can have a shorter largest gap.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from pathlib import Path

# run as a script, this file's folder comes first on sys.path and bench/planner.py would shadow
# the `planner` package: look packages up from the project root instead
_BENCH = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _BENCH]

import numpy as np  # noqa: E402

from app.run_scenario import run_scenario  # noqa: E402
from controller.robot_config import load_robot_config  # noqa: E402
from sim.scenario import load_scenario  # noqa: E402


def _run(name: str, seconds: float, pin: bool, planner: bool) -> dict:
    sc = load_scenario(name)
    path = sc.path.model_copy(update={"obstacle_metric": planner})
    sc = sc.model_copy(update={"duration": seconds, "path": path})
    return run_scenario(sc, load_robot_config(), 0, progress=False, realtime=True, pin=pin).summary


def host_gaps(seconds: float, cpu: int | None) -> dict:
    """The gaps between consecutive clock reads of a loop that does nothing else, on `cpu`
    (None: where the OS puts it): the largest, and how many were over 1 ms and over 5 ms."""
    before = os.sched_getaffinity(0)
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    gc.disable()
    try:
        clock, over_1, over_5, largest = time.perf_counter_ns, 0, 0, 0
        t = start = clock()
        end = start + int(seconds * 1e9)
        while t < end:
            now = clock()
            gap = now - t
            if gap > 1_000_000:
                over_1 += 1
                over_5 += gap > 5_000_000
                largest = max(largest, gap)
            t = now
    finally:
        gc.enable()
        os.sched_setaffinity(0, before)
    return {"host_max_gap_ms": largest / 1e6, "host_gaps_over_1ms": over_1,
            "host_gaps_over_5ms": over_5}  # fmt: skip


def _figures(run: dict) -> dict:
    """The JSON figures of one pair of runs (with the planner, and the baseline's overruns)."""
    c, p = run["with planner"]["control"], run["with planner"]["planner"]
    base = run["baseline (no planner)"]["control"]
    return {"cycle_overrun_share": c["cycle_overrun_share"], "max_gap_ms": c["max_gap_ms"],
            "cycle_us_p50": c["cycle_us_p50"], "cycle_us_p99": c["cycle_us_p99"],
            "cycle_us_max": c["cycle_us_max"],
            "planner_rate_hz_while_moving": p["rate_hz_while_moving"],
            "replan_ms_p50": p["replan_ms_p50"], "replan_ms_p99": p["replan_ms_p99"],
            "replan_ms_max": p["replan_ms_max"], "late_plans": p["late_plans"],
            "baseline_cycle_overrun_share": base["cycle_overrun_share"],
            "baseline_max_gap_ms": base["max_gap_ms"]}  # fmt: skip


def _print(run: dict) -> None:
    for label, s in run.items():
        c = s["control"]
        print(f"  {label:22s} cycle us p50 {c['cycle_us_p50']:6.0f} p99 {c['cycle_us_p99']:6.0f} "
              f"max {c['cycle_us_max']:7.0f}; over 1 ms {100 * c['cycle_overrun_share']:.2f}% "
              f"(goal <= 0.1%); largest gap {c['max_gap_ms']:.1f} ms (goal <= 3); "
              f"success {s['success']}")  # fmt: skip
    p = run["with planner"]["planner"]
    print(f"  planner: {p['replans']} plans, replan ms p50 {p['replan_ms_p50']:.1f} p99 "
          f"{p['replan_ms_p99']:.1f} max {p['replan_ms_max']:.1f}; answered "
          f"{p['rate_hz_while_moving']:.0f} /s while obstacles move (goal >= 300); late "
          f"{p['late_plans']}; reads or switches left to a later cycle "
          f"{p['deferred']}")  # fmt: skip
    f = _figures(run)
    print(f"  overrun share with / without the planner process: {f['cycle_overrun_share']:.4f} / "
          f"{f['baseline_cycle_overrun_share']:.4f}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="pour_dynamic")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=1,
                    help="pairs of runs; the JSON holds each run's figures and their medians "
                         "(a shared VM's speed varies from minute to minute)")  # fmt: skip
    ap.add_argument("--no-pin", action="store_true", help="let the OS place both processes")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat: must be at least 1 (got {args.repeat})")
    pin = not args.no_pin
    print(f"{args.scenario}, {args.seconds:.0f} s paced to the wall clock, pinned: {pin}")
    figures = []
    for k in range(args.repeat):
        host = host_gaps(args.seconds, 0 if pin else None)
        print(f"  host alone (a loop reading the clock on the loop's core): largest gap "
              f"{host['host_max_gap_ms']:.1f} ms, gaps over 1 ms {host['host_gaps_over_1ms']}, "
              f"over 5 ms {host['host_gaps_over_5ms']}")  # fmt: skip
        run = {"with planner": _run(args.scenario, args.seconds, pin, True),
               "baseline (no planner)": _run(args.scenario, args.seconds, pin, False)}  # fmt: skip
        if args.repeat > 1:
            print(f" run {k + 1} of {args.repeat}")
        _print(run)
        figures.append({**_figures(run), **host})
    median = {key: float(np.median([f[key] for f in figures])) for key in figures[0]}
    if args.repeat > 1:
        print(f" median of {args.repeat}: over 1 ms {100 * median['cycle_overrun_share']:.2f}% "
              f"(baseline {100 * median['baseline_cycle_overrun_share']:.2f}%), largest gap "
              f"{median['max_gap_ms']:.1f} ms (baseline {median['baseline_max_gap_ms']:.1f}), "
              f"{median['planner_rate_hz_while_moving']:.0f} answers/s, replan p99 "
              f"{median['replan_ms_p99']:.1f} ms")  # fmt: skip
    if args.json:
        out = {"scenario": args.scenario, "seconds": args.seconds, "pinned": pin,
               "repeat": args.repeat, **median, "runs": figures}  # fmt: skip
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
