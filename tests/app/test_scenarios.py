"""The shipped scripted scenarios, run closed-loop on the MuJoCo Panda (lock-step, real parts)."""

from __future__ import annotations

import numpy as np
import pytest

from app.run_scenario import RunResult, run_scenario
from controller.quaternion import quat_angle
from model.config_io import ConfigError
from sim.scenario import SCENARIO_DIR, load_scenario
from tests.app.scenario_checks import check_success

SHIPPED = sorted(p.stem for p in SCENARIO_DIR.glob("scripted_*.yaml"))
_cache: dict[tuple[str, int, bool], RunResult] = {}


def run(robot_cfg, name: str, seed: int = 0, distance_constraints: bool = True) -> RunResult:
    key = (name, seed, distance_constraints)
    if key not in _cache:
        _cache[key] = run_scenario(
            load_scenario(name), robot_cfg, seed, distance_constraints, progress=False
        )
    return _cache[key]


def test_the_three_required_scenarios_ship():
    assert {"scripted_free", "scripted_crossing_obstacle", "scripted_elbow_obstacle"} <= set(
        SHIPPED
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("seed", range(5))
def test_scenario_succeeds_within_limits(robot_cfg, name, seed):
    check_success(run(robot_cfg, name, seed).summary)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["scripted_crossing_obstacle", "scripted_elbow_obstacle"])
def test_distance_constraints_are_what_avoids_the_obstacle(robot_cfg, name):
    on = run(robot_cfg, name).summary
    off = run(robot_cfg, name, distance_constraints=False).summary
    print(
        f"\n{name}: with distance rows {on['collisions']} collisions, clearance "
        f"{on['min_clearance_m']:.4f} m; without {off['collisions']} collisions, clearance "
        f"{off['min_clearance_m']:.4f} m"
    )
    assert on["collisions"] == 0 and on["min_clearance_m"] >= on["safety_margin_m"] - 0.002
    assert off["collisions"] > 0 and off["min_clearance_m"] < 0


def test_free_tracking_accuracy(robot_cfg):
    s = run(robot_cfg, "scripted_free").summary
    print(f"\ntracking RMS {s['tracking_rms_m'] * 1e3:.3f} mm, {s['tracking_rms_deg']:.3f} deg")
    assert s["tracking_rms_m"] <= 0.005
    assert s["tracking_rms_deg"] <= 2.0


def _finite_difference(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    v = np.diff(x, axis=0) / dt
    return v, np.diff(v, axis=0) / dt


def test_commanded_tcp_keeps_the_timing_limits_across_the_replacement(robot_cfg):
    sc = load_scenario("scripted_free")
    res = run(robot_cfg, "scripted_free")
    lim = robot_cfg.timing
    v_max = min(lim.max_linear_velocity, sc.max_linear_velocity or np.inf)
    dt = robot_cfg.control_period
    cmd = res.log["command_pose"]
    v, a = _finite_difference(cmd[:, :3], dt)
    speed, acc = np.linalg.norm(v, axis=1), np.linalg.norm(a, axis=1)
    q = cmd[:, 3:]
    ang = np.array([quat_angle(q[i], q[i + 1]) for i in range(len(q) - 1)]) / dt
    i_rep = round(sc.replace_path.at / dt)
    print(
        f"\ncommanded TCP: max speed {speed.max():.4f} m/s (limit {v_max}), max acc "
        f"{acc.max():.3f} m/s^2 (limit {lim.max_linear_acceleration}), max angular speed "
        f"{ang.max():.3f} rad/s (limit {lim.max_angular_velocity}); speed at the replacement "
        f"{speed[i_rep]:.3f} m/s"
    )
    assert speed[i_rep] > 0.05  # the path really was replaced mid-motion
    assert speed.max() <= v_max * 1.02
    assert acc.max() <= lim.max_linear_acceleration * 1.02 + 1e-3
    assert ang.max() <= lim.max_angular_velocity * 1.02
    window = slice(i_rep - 20, i_rep + 20)
    assert np.max(np.abs(np.diff(speed[window]))) < 2e-3  # no jump in commanded speed


def test_a_replacement_after_the_run_ends_is_refused(tmp_path):
    import yaml

    data = load_scenario("scripted_free").model_dump(mode="json")
    data["replace_path"]["at"] = data["duration"]
    path = tmp_path / "late.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"replace_path\.at: 11 s is not before the run ends"):
        load_scenario(str(path))
