"""run-controller --robot franka against franky-sim's server: a scripted and a geodesic scenario
with a sphere run through the real libfranka protocol and pass what run-controller asserts in
MuJoCo (goal reached, no limit violated, clearance at least the margin minus 2 mm, a clean stop,
a complete run folder); a server killed mid-run ends the run with a clear message and a complete
run folder."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from sim.cli import run_controller

pytestmark = pytest.mark.realtime


def _run(host: str, scenario: str, out) -> int:
    return run_controller(["--scenario", scenario, "--robot", "franka", "--host", host, "--yes",
                           "--no-realtime-kernel", "--out", str(out), "--quiet"])  # fmt: skip


@pytest.mark.parametrize("scenario", ["scripted_crossing_obstacle", "grasp_static_obstacle"])
def test_a_scenario_runs_on_the_franka(server, tmp_path, scenario, capsys):
    _, host = server
    out = tmp_path / scenario
    assert _run(host, scenario, out) == 0
    s = json.loads((out / "summary.json").read_text())
    print(f"\n{scenario} on franky-sim: goal {1e3 * s['goal_position_error_m']:.1f} mm, "
          f"clearance {s['min_clearance_m']}, {s['control']['cycles']} cycles")  # fmt: skip
    assert s["success"] and s["stop_reason"] == ""
    assert s["robot"] == {"kind": "franka", "host": host, "description": "fr3"}
    assert s["goal_position_error_m"] <= 0.01 and s["goal_orientation_error_deg"] <= 5.0
    assert s["limit_violations"] == {"joint_position": 0, "joint_velocity": 0, "torque": 0}
    assert s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    log = np.load(out / "log.npz")
    assert len(log["q"]) == s["control"]["cycles"] > 1000
    assert any(out.glob("*.png"))  # the run's figures


def test_a_server_killed_mid_run_ends_it_with_a_message(server, tmp_path, capsys):
    proc, host = server
    out = tmp_path / "killed"
    timer = threading.Timer(6.0, proc.kill)  # the move to the start, then a few s of the run
    timer.start()
    try:
        rc = _run(host, "scripted_crossing_obstacle", out)
    finally:
        timer.cancel()
    err = capsys.readouterr().err
    assert rc == 1 and "connection is lost" in err
    s = json.loads((out / "summary.json").read_text())
    assert "connection is lost" in s["stop_reason"] and not s["success"]
    assert len(np.load(out / "log.npz")["q"]) == s["control"]["cycles"] > 0
