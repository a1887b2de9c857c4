"""Soak: the pour skill repeated, can to cup and back, for 10 minutes in real time while
three spheres wander across its path (bench/soak_pour.yaml), and what a long run does: collisions,
the smallest clearance against the margin, control cycles over 1 ms per minute (the first minute
against the last) and the resident memory of the control and the planner process (minute 1
against the end).

    python bench/soak.py [--minutes 10] [--seed 0] [--no-pin] [--json FILE] [--window FILE.npz]

--window keeps the log's 4 s around the smallest clearance (q, dq, tau, obstacle positions, ...),
enough to replay that moment from its state.

Goals: zero collisions, clearance never below the margin minus 2 mm, overruns per minute not
growing from the first minute to the last, resident memory growth under 50 MB. The run's log
arrays are allocated (and written once) before the loop starts, so memory that grows during it
is what the loop itself keeps.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

_BENCH = Path(__file__).resolve().parent  # bench/planner.py would shadow the planner package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _BENCH]

import numpy as np  # noqa: E402

from app.run_scenario import run_scenario  # noqa: E402
from controller.robot_config import load_robot_config  # noqa: E402
from sim.scenario import load_scenario  # noqa: E402

SCENARIO = _BENCH / "soak_pour.yaml"


def per_minute(log: dict[str, np.ndarray], steps: int = 60_000) -> list[dict]:
    """Per minute of control steps: cycles over 1 ms, and of those the ones whose control step
    alone took over 1 ms; the step's p50 and p99 (its work is the same from minute to minute,
    so a shift in them is the machine's speed or the loop degrading); the longest cycle; the
    smallest clearance."""
    out = []
    for k in range(0, len(log["cycle_us"]), steps):
        cut = slice(k, k + steps)
        c, step = log["cycle_us"][cut], log["step_us"][cut]
        over = c > 1000.0
        out.append({"minute": k // steps + 1, "overruns": int(np.count_nonzero(over)),
                    "overruns_step_alone": int(np.count_nonzero(over & (step > 1000.0))),
                    "cycles": len(c), "step_us_p50": float(np.percentile(step, 50)),
                    "step_us_p99": float(np.percentile(step, 99)),
                    "cycle_ms_max": float(c.max()) / 1e3,
                    "min_clearance_m": float(np.min(log["clearance"][cut]))})  # fmt: skip
    return out


def overrun_trend(minutes: list[dict]) -> dict[str, float]:
    """The step's p50 in the first and the last minute, and the correlation across the minutes
    of their overrun counts with the step's p50 (nan for fewer than 3 minutes or no spread)."""
    over = np.array([m["overruns"] for m in minutes], dtype=float)
    p50 = np.array([m["step_us_p50"] for m in minutes])
    r = float("nan")
    if len(minutes) >= 3 and over.std() > 0 and p50.std() > 0:
        r = float(np.corrcoef(over, p50)[0, 1])
    return {"step_p50_first_us": float(p50[0]), "step_p50_last_us": float(p50[-1]),
            "overruns_vs_step_p50_r": r}  # fmt: skip


def closest_moment(log: dict[str, np.ndarray], dt: float = 1e-3) -> dict[str, float]:
    """When the clearance was smallest, and what the loop did in the half second before: the
    largest gap between control cycles and the QP's fallbacks (relaxed QP or braking)."""
    i = int(np.argmin(log["clearance"]))
    k0 = max(0, i - round(0.5 / dt))
    before = slice(k0, i + 1)
    fell, relaxed = log["fallback"][before], log["relaxed"][before]
    fallbacks = np.flatnonzero(log["fallback"])
    return {"time_s": i * dt, "clearance_m": float(log["clearance"][i]),
            "cycle_us_max_before": float(log["cycle_us"][before].max()),
            "fallbacks_before": int(np.count_nonzero(fell)),
            "braked_before": int(np.count_nonzero(fell & ~relaxed)),
            "fallback_times_s": (fallbacks[:20] * dt).round(3).tolist()}  # fmt: skip


def write_window(path: Path, log: dict[str, np.ndarray], t: float, half: float = 2.0,
                 dt: float = 1e-3) -> None:  # fmt: skip
    """The per-step log arrays from t - half to t + half, to replay the closest moment."""
    i, k = round(t / dt), round(half / dt)
    n = len(log["clearance"])
    cut = slice(max(0, i - k), min(n, i + k))
    arrays = {key: v[cut] for key, v in log.items() if isinstance(v, np.ndarray) and len(v) == n}
    np.savez_compressed(path, obstacle_radius=log["obstacle_radius"], **arrays)


def memory_growth(rss: np.ndarray) -> dict[str, float]:
    """Resident MiB of each process at the end of minute 1 and at the end, and the growth."""
    rss = rss[np.isfinite(rss[:, 0])]
    first = rss[min(60, len(rss) - 1)]
    last = rss[-1]
    out = {}
    for j, who in enumerate(("control", "planner")):
        if np.isfinite(first[j]) and np.isfinite(last[j]):
            out[f"{who}_rss_mb_minute_1"] = float(first[j])
            out[f"{who}_rss_mb_end"] = float(last[j])
            out[f"{who}_rss_growth_mb"] = float(last[j] - first[j])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-pin", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--window", type=Path, help="write the 4 s around the closest moment (.npz)")
    a = ap.parse_args()
    sc = load_scenario(str(SCENARIO)).model_copy(update={"duration": 60.0 * a.minutes})
    cfg = load_robot_config()
    res = run_scenario(sc, cfg, a.seed, progress=True, realtime=True,
                       pin=not a.no_pin)  # fmt: skip
    s, log = res.summary, res.log
    minutes = per_minute(log)
    mem = memory_growth(log["rss_mb"])
    closest = closest_moment(log)
    first, last = minutes[0]["overruns"], minutes[-1]["overruns"]
    print(f"soak: {a.minutes:g} min of {sc.name} (seed {a.seed}), {s['planner']['legs'] + 1} legs")
    print(f"  collisions {s['collisions']} (goal 0); smallest clearance "
          f"{1e3 * s['min_clearance_m']:.1f} mm (goal >= margin - 2 = "
          f"{1e3 * s['safety_margin_m'] - 2:.0f} mm); limit violations "
          f"{sum(s['limit_violations'].values())}; QP fallbacks "
          f"{s['control']['qp_fallbacks']} {s['control']['qp_fallback_reasons']}, of them "
          f"relaxed {s['control']['qp_relaxed']}, braked "
          f"{s['control']['qp_fallbacks'] - s['control']['qp_relaxed']}")  # fmt: skip
    print(f"  table contacts {s['table_contacts']} (goal 0); smallest height of a link above the "
          f"table {1e3 * s['min_table_clearance_m']:.1f} mm (the barrier keeps "
          f"{1e3 * cfg.qp.table_margin:.0f})")  # fmt: skip
    print(f"  smallest clearance at {closest['time_s']:.3f} s; in the 0.5 s before it the longest "
          f"cycle took {closest['cycle_us_max_before'] / 1e3:.1f} ms and "
          f"{closest['fallbacks_before']} steps fell back ({closest['braked_before']} of them to "
          f"braking, the others to the relaxed QP; all fallbacks at "
          f"{closest['fallback_times_s']} s)")  # fmt: skip
    for m in minutes:
        print(f"  minute {m['minute']:2d}: cycles over 1 ms {m['overruns']:5d} of {m['cycles']} "
              f"({100 * m['overruns'] / m['cycles']:.2f}%; the step alone "
              f"{m['overruns_step_alone']:5d}),"
              f" step us p50 {m['step_us_p50']:4.0f} p99 {m['step_us_p99']:5.0f}, longest cycle "
              f"{m['cycle_ms_max']:5.1f} ms, smallest clearance "
              f"{1e3 * m['min_clearance_m']:.1f} mm")  # fmt: skip
    print(
        f"  overruns, last minute against the first: {last} vs {first} "
        f"(ratio {last / max(first, 1):.2f}; goal: not growing)"
    )
    trend = overrun_trend(minutes)
    print(f"  the step's p50, last minute against the first: {trend['step_p50_last_us']:.0f} vs "
          f"{trend['step_p50_first_us']:.0f} us; per minute, overruns against the step's p50: "
          f"correlation {trend['overruns_vs_step_p50_r']:.2f} (the step's work is the same each "
          f"minute: a slower step is a slower machine)")  # fmt: skip
    for who in ("control", "planner"):
        if f"{who}_rss_growth_mb" in mem:
            print(f"  {who} process resident memory: {mem[f'{who}_rss_mb_minute_1']:.1f} MiB after "
                  f"minute 1, {mem[f'{who}_rss_mb_end']:.1f} MiB at the end: growth "
                  f"{mem[f'{who}_rss_growth_mb']:+.1f} MiB (goal < 50)")  # fmt: skip
    p = s["planner"]
    print(f"  planner: {p['replans']} re-plans, p50 {p['replan_ms_p50']:.1f} ms, p99 "
          f"{p['replan_ms_p99']:.1f} ms, late {p['late_plans']}, failed {p['failed']}, "
          f"{p['rate_hz_while_moving']:.0f} answers/s while obstacles move; largest gap "
          f"{s['control']['max_gap_ms']:.1f} ms")  # fmt: skip
    if a.window:
        write_window(a.window, log, closest["time_s"])
    if a.json:
        out = {"minutes": a.minutes, "seed": a.seed, "legs": p["legs"] + 1,
               "collisions": s["collisions"], "min_clearance_m": s["min_clearance_m"],
               "table_contacts": s["table_contacts"],
               "min_table_clearance_m": s["min_table_clearance_m"],
               "safety_margin_m": s["safety_margin_m"], "limit_violations": s["limit_violations"],
               "qp_fallbacks": s["control"]["qp_fallbacks"], "per_minute": minutes,
               "overruns_first_minute": first, "overruns_last_minute": last, **trend, **mem,
               "closest": closest,
               "planner": p, "control": s["control"]}  # fmt: skip
        a.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
