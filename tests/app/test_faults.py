"""Fault injection: each fault of sim.faults injected into the default scenario
(grasp_moving_obstacle, lock-step unless said otherwise) on the real MuJoCo Panda, planner, QP.
Each run: zero collisions, zero limit violations, no NaN torque, and summary.json's `faults`
names the fault and says how it was handled."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app.run_scenario import RunResult, run_scenario
from controller.obstacle_feed import ObstacleFeed
from geometry.spheres import Spheres
from model.config_io import ConfigError
from sim.scenario import Scenario, load_scenario

BASE = "grasp_moving_obstacle"
pytestmark = pytest.mark.xdist_group("fault_runs")  # on one xdist worker: `clean` is run once


def with_faults(faults: list[dict[str, Any]], **changes: Any) -> Scenario:
    data = load_scenario(BASE).model_dump()
    data.update(changes, faults=faults)
    return Scenario.model_validate(data)


def check_safe(res: RunResult, kind: str) -> dict[str, Any]:
    s = res.summary
    assert s["collisions"] == 0
    assert sum(s["limit_violations"].values()) == 0
    assert not s["non_finite"] and np.isfinite(res.log["tau"]).all()
    assert s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    (fault,) = [f for f in s["faults"]["injected"] if f["type"] == kind]
    print(f"\n{kind}: {fault['how']}")
    assert fault["handled"] and s["faults"]["handled"] == len(s["faults"]["injected"])
    return fault


@pytest.fixture(scope="module")
def clean(robot_cfg) -> RunResult:
    return run_scenario(load_scenario(BASE), robot_cfg, 0, progress=False)


@pytest.mark.slow
def test_planner_killed_lockstep_keeps_the_path_and_brakes(robot_cfg, clean):
    res = run_scenario(with_faults([{"type": "planner_killed", "at": 0.4}]), robot_cfg, 0,
                       progress=False)  # fmt: skip
    check_safe(res, "planner_killed")
    p = res.summary["planner"]
    assert p["planner_died"] and p["braked_at_step"] == 400
    cmd = res.log["command_pose"][:, :3]
    speed = np.linalg.norm(np.diff(cmd, axis=0), axis=1) / 1e-3
    assert speed[-100:].max() == 0.0  # at rest
    # it stopped short of the goal, on the path it had: the command never jumped
    assert res.summary["goal_position_error_m"] > 0.05
    assert np.abs(np.diff(speed)).max() / 1e-3 < 2 * robot_cfg.timing.max_linear_acceleration


@pytest.mark.slow
@pytest.mark.timing
def test_planner_process_killed_in_real_time(robot_cfg):
    sc = with_faults([{"type": "planner_killed", "at": 1.0}], duration=4.0)
    res = run_scenario(sc, robot_cfg, 0, progress=False, realtime=True)
    fault = check_safe(res, "planner_killed")
    p = res.summary["planner"]
    assert p["planner_died"] and p["braked_at_step"] is not None
    assert 1000 <= p["braked_at_step"] <= 1200, fault["how"]  # seen within 0.2 s


@pytest.mark.slow
@pytest.mark.parametrize(
    "realtime",
    [False, pytest.param(True, marks=pytest.mark.timing)],  # real time: with the timing tests
    ids=["lockstep", "realtime"],
)
def test_planner_delayed_200_ms(robot_cfg, realtime):
    sc = with_faults([{"type": "planner_delay", "at": 0.0, "delay": 0.2}],
                     duration=4.0 if realtime else 10.0)  # fmt: skip
    # a re-plan whenever the sphere moved (not only when it blocks the path), so that delayed
    # answers keep meeting a command that has moved on
    sc = sc.model_copy(update={"path": sc.path.model_copy(update={"keep_clear": False})})
    res = run_scenario(sc, robot_cfg, 0, progress=False, realtime=realtime)
    check_safe(res, "planner_delay")
    p = res.summary["planner"]
    assert p["late_plans"] > 0  # the delayed answers came after their join pose: dropped
    if not realtime:
        assert res.summary["success"]  # the path it had still gets there


@pytest.mark.slow
def test_an_obstacle_appears_inside_the_influence_distance(robot_cfg, clean):
    at = 1.5
    i = round(at / 1e-3)
    tcp = clean.log["tcp_pose"][i + 300, :3]  # where the hand will be 0.3 s later
    radius, margin = 0.04, load_scenario(BASE).safety_margin
    centre = tcp + np.array([0.0, 0.0, -(radius + margin + 0.025)])  # just below that
    obstacles = [o.model_dump() for o in load_scenario(BASE).obstacles]
    obstacles.append({"radius": radius, "motion": {"type": "static", "position": centre.tolist()}})
    sc = with_faults([{"type": "obstacle_appears", "obstacle": 1, "at": at}], obstacles=obstacles)
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    fault = check_safe(res, "obstacle_appears")
    assert "inside the influence distance" in fault["how"]
    assert np.all(res.log["obstacle_position"][: i - 1, 1] == 10.0)  # out of reach before
    after = res.log["obstacle_position"][i + 1 :, 1]
    assert np.all(after == after[0]) and np.abs(after[0] - centre).max() <= 0.01  # (jitter)


@pytest.mark.slow
def test_qp_forced_infeasible_falls_back_to_braking(robot_cfg):
    sc = with_faults([{"type": "qp_infeasible", "at": 1.0, "duration": 0.1}])
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    fault = check_safe(res, "qp_infeasible")
    assert fault["how"].startswith("100 of 100")
    assert res.summary["control"]["qp_fallbacks"] >= 100
    assert res.summary["control"]["qp_relaxed"] == 0  # its rows are hard in the relaxed QP too
    assert not res.log["fallback"][:1000].any() and res.log["fallback"][1000:1100].all()
    assert res.summary["success"]  # and then it goes on to the goal


@pytest.mark.slow
def test_joint_sensor_noise_is_tolerated(robot_cfg, clean):
    sc = with_faults([{"type": "sensor_noise", "position_sigma": 1e-4, "velocity_sigma": 1e-3}])
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    check_safe(res, "sensor_noise")
    assert res.summary["success"]
    assert res.summary["tracking_rms_m"] < clean.summary["tracking_rms_m"] + 0.002


@pytest.mark.slow
def test_a_nan_in_the_obstacle_feed_is_rejected(robot_cfg):
    sc = with_faults([{"type": "obstacle_nan", "obstacle": 0, "at": 0.5, "duration": 0.05}])
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    fault = check_safe(res, "obstacle_nan")
    assert fault["how"].startswith("50 steps") and res.summary["obstacle_feed_rejected"] == 50
    assert res.summary["success"]


def test_obstacle_feed_keeps_the_last_valid_state():
    feed = ObstacleFeed()
    z = np.zeros((2, 3))
    good = Spheres(np.array([[0.5, 0.0, 0.3], [0.4, 0.1, 0.2]]), z, z.copy(),
                         np.array([0.05, 0.03]))  # fmt: skip
    assert feed.accept(good) is good
    bad = Spheres(np.array([[np.nan, 0.0, 0.3], [0.41, 0.1, 0.2]]), z, z.copy(),
                        np.array([0.05, 0.03]))  # fmt: skip
    out = feed.accept(bad)
    np.testing.assert_array_equal(out.position, [[0.5, 0.0, 0.3], [0.41, 0.1, 0.2]])
    assert feed.rejected == 1 and np.isnan(bad.position[0, 0])  # the input is not changed
    bad_radius = Spheres(good.position.copy(), z, z.copy(), np.array([0.05, -1.0]))
    np.testing.assert_array_equal(feed.accept(bad_radius).radius, [0.05, 0.03])
    first = ObstacleFeed().accept(bad)  # never valid: moved out of reach
    assert np.all(first.position[0] >= 100.0) and np.isfinite(first.position).all()


@pytest.mark.parametrize(
    "faults, why",
    [
        ([{"type": "obstacle_nan", "obstacle": 3, "at": 1.0}], "no obstacle 3"),
        ([{"type": "planner_killed", "at": 1.0}] * 2, "at most one planner_killed"),
        ([{"type": "qp_infeasible", "at": 1.0, "duration": -1}], "duration"),
        ([{"type": "meteor", "at": 1.0}], "type"),
        ([{"type": "planner_killed", "at": 10.0}], r"faults\[0\]\.at: 10 s is not before the run"),
    ],
)
def test_bad_fault_options_are_rejected(faults, why, tmp_path):
    import yaml

    data = load_scenario(BASE).model_dump(mode="json")
    data["faults"] = faults
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=why):
        load_scenario(str(path))
