"""Real time on two cores (issue 5), loose bounds (the figures come from bench/realtime.py): the
loop paced to the wall clock with the planner in its own process keeps its 1 ms cycle nearly
always, never stalls, and the planner keeps answering while the obstacle moves."""

from __future__ import annotations

import pytest

from sim.run_scenario import run_scenario
from sim.scenario import load_scenario


@pytest.mark.timing
def test_realtime_pinned_run_keeps_its_deadline(robot_cfg):
    sc = load_scenario("pour_dynamic")  # two spheres moving during 2.5-4.5 s and 6-8 s
    sc = sc.model_copy(update={"duration": 9.0})
    s = run_scenario(sc, robot_cfg, 0, progress=False, realtime=True, pin=True).summary
    c, p = s["control"], s["planner"]
    print(f"\nrealtime 9 s of pour_dynamic: cycle us p50 {c['cycle_us_p50']:.0f} p99 "
          f"{c['cycle_us_p99']:.0f}, "
          f"over 1 ms {100 * c['cycle_overrun_share']:.2f}%, largest gap {c['max_gap_ms']:.1f} "
          f"ms; planner {p['answers']} answers, {p['rate_hz_while_moving']:.0f}/s while the "
          f"obstacle moves, replan p99 {p['replan_ms_p99']:.1f} ms, late "
          f"{p['late_plans']}")  # fmt: skip
    assert c["steps"] == 9000 and c["mode"] == "realtime" and p["mode"] == "realtime"
    # loose: on this shared VM one run's overrun share ranged 0.2-6% (bench/realtime.py --repeat
    # gives the figures); a loop that were not paced, or waited for the planner, fails it
    assert c["cycle_overrun_share"] <= 0.15
    assert c["cycle_us_p50"] < 1000.0
    assert c["max_gap_ms"] <= 50.0
    assert p["answers"] >= 20 and p["rate_hz_while_moving"] >= 10.0  # measured 19-20/s
    assert s["collisions"] == 0
