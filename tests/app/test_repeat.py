"""A repeated skill (`repeat: true`, what bench/soak.py runs for 10 minutes): at the goal the arm
plans the way back to the start, and so on, each leg a geodesic from rest, safe all along."""

from __future__ import annotations

import numpy as np
import pytest

from app.run_scenario import run_scenario
from sim.scenario import load_scenario


@pytest.mark.slow
def test_repeated_grasp_goes_back_and_forth(robot_cfg):
    sc = load_scenario("grasp_moving_obstacle").model_copy(update={"repeat": True,
                                                                   "duration": 24.0})  # fmt: skip
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    s, log = res.summary, res.log
    legs = s["planner"]["legs"]
    print(f"\n{legs + 1} legs in {sc.duration} s, clearance {1e3 * s['min_clearance_m']:.1f} mm")
    assert legs >= 2
    assert s["collisions"] == 0 and sum(s["limit_violations"].values()) == 0
    assert not s["non_finite"] and s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    # it comes back to the start pose (within the goal tolerance) between the legs
    start = log["tcp_pose"][0, :3]
    assert np.linalg.norm(log["tcp_pose"][:, :3] - start, axis=1)[5000:].min() < 0.01
    cmd = log["command_pose"][:, :3]
    assert np.linalg.norm(np.diff(cmd, axis=0), axis=1).max() < 1e-3  # no jump at a new leg


def test_repeat_needs_a_planned_geodesic():
    from model.config_io import ConfigError
    from sim.scenario import Scenario

    data = load_scenario("scripted_free").model_dump()
    with pytest.raises((ConfigError, ValueError), match="repeat"):
        Scenario.model_validate({**data, "repeat": True})
