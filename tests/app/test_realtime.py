"""Real time on two cores, loose bounds (the figures come from bench/realtime.py): the
loop paced to the wall clock with the planner in its own process keeps its 1 ms cycle nearly
always, never stalls, and the planner keeps answering while the obstacle moves.

The 1 ms deadline is the machine's as much as the loop's: on a VM running 3-5 times slower than
usual, the control step alone takes 1-1.5 ms and every cycle overruns, paced or not. So the test
first times the same scenario in lock-step on this machine (the cycle without the synchronous
re-plans) and checks the paced run against 1 ms or, where the machine cannot do a cycle in 1 ms
even unpaced, against twice its lock-step median (on such a VM the paced cycles spread wider:
lock-step median 1,041 us, paced p50 1,075 and p99 2,350 us; 18% of them over 1.5 times the
median, 1-3% over twice it). What it checks is what the real-time loop
adds: pacing, the planner in its own process, the switch-in within the cycle's budget."""

from __future__ import annotations

import numpy as np
import pytest

from app.run_scenario import run_scenario
from sim.scenario import load_scenario

DEADLINE_US = 1000.0
UNPACED_FACTOR = 2.0  # the deadline on a machine whose lock-step cycle median is over 1/2 ms


def deadline_for_this_machine(lockstep_log: dict[str, np.ndarray]) -> tuple[float, float]:
    """(lock-step cycle median without the synchronous re-plans in us, the deadline to check)."""
    cycle = lockstep_log["cycle_us"][1:] - lockstep_log["replan_us"][1:]
    median = float(np.median(cycle))
    return median, max(DEADLINE_US, UNPACED_FACTOR * median)


@pytest.mark.timing
def test_realtime_pinned_run_keeps_its_deadline(robot_cfg):
    sc = load_scenario("pour_dynamic")  # two spheres moving during 2.5-4.5 s and 6-8 s
    lock = run_scenario(sc.model_copy(update={"duration": 3.0}), robot_cfg, 0, progress=False)
    lock_p50, deadline = deadline_for_this_machine(lock.log)
    sc = sc.model_copy(update={"duration": 9.0})
    res = run_scenario(sc, robot_cfg, 0, progress=False, realtime=True, pin=True)
    s, cycle = res.summary, res.log["cycle_us"]
    c, p = s["control"], s["planner"]
    over = float(np.mean(cycle > deadline))
    print(f"\nthis machine, lock-step: cycle median {lock_p50:.0f} us, so the deadline checked "
          f"is {deadline:.0f} us\nrealtime 9 s of pour_dynamic: cycle us p50 "
          f"{c['cycle_us_p50']:.0f} p99 {c['cycle_us_p99']:.0f}, over 1 ms "
          f"{100 * c['cycle_overrun_share']:.2f}%, over {deadline:.0f} us {100 * over:.2f}%, "
          f"largest gap {c['max_gap_ms']:.1f} ms; planner {p['answers']} answers, "
          f"{p['rate_hz_while_moving']:.0f}/s while the obstacle moves, replan p99 "
          f"{p['replan_ms_p99']:.1f} ms, late {p['late_plans']}")  # fmt: skip
    assert c["steps"] == 9000 and c["mode"] == "realtime" and p["mode"] == "realtime"
    # loose: on this shared VM one run's overrun share ranged 0.2-6% (bench/realtime.py --repeat
    # gives the figures); a loop that were not paced, or waited for the planner, fails it
    assert over <= 0.15
    assert c["cycle_us_p50"] < deadline
    assert c["max_gap_ms"] <= 50.0
    assert p["answers"] >= 20 and p["rate_hz_while_moving"] >= 10.0  # measured 19-20/s
    assert s["collisions"] == 0
