"""run-controller --robot franka against franky-sim's server: a scripted and a geodesic scenario
with a sphere run through the real libfranka protocol and pass what run-controller asserts in
MuJoCo (goal reached, no limit violated, clearance at least the margin minus 2 mm, a clean stop,
a complete run folder); a server killed mid-run ends the run with a clear message and a complete
run folder."""

from __future__ import annotations

import json
import socket
import threading

import numpy as np
import pytest

from app.cli import run_controller
from robots.live_obstacles import send_spheres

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


def test_obstacles_from_a_live_feed_are_kept_clear_of(server, tmp_path):
    """A perception process (a thread here) sends the sphere of grasp_static_obstacle at 100 Hz,
    with a NaN reading every tenth datagram and, every hundredth, a sphere far outside the
    workspace: the run keeps the margin from the sphere it was sent and counts what the feed
    rejected."""
    _, host = server
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]  # a free port, for the run to listen on
    stop = threading.Event()

    def publish() -> None:
        k = 0
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            while not stop.wait(0.01):
                k += 1
                centre = (float("nan"), 0.0, 0.0) if k % 10 == 0 else (0.30, -0.12, 0.19)
                spheres = [(0, centre, (0.0, 0.0, 0.0), 0.05)]
                if k % 100 == 50:
                    spheres.append((1, (9.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.05))
                send_spheres(("127.0.0.1", port), spheres, sock=s)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    out = tmp_path / "live"
    try:
        rc = run_controller(["--scenario", "grasp_static_obstacle", "--robot", "franka",
                             "--host", host, "--yes", "--no-realtime-kernel", "--out", str(out),
                             "--quiet", "--obstacles-from", f"127.0.0.1:{port}",
                             "--obstacle-slots", "2"])  # fmt: skip
    finally:
        stop.set()
        thread.join(2)
    s = json.loads((out / "summary.json").read_text())
    by = s["obstacle_feed_rejected_by"]
    print(f"\nlive feed: {s['live_obstacles']}, rejected {by}, stop {s['stop_reason']!r}, "
          f"success {s['success']}, clearance "
          f"{s['min_clearance_m']}, goal {1e3 * s['goal_position_error_m']:.1f} mm")  # fmt: skip
    assert rc == 0 and s["success"]
    assert s["live_obstacles"]["received"] > 500 and by["non_finite"] > 0
    assert by["outside"] > 0  # sphere 1, each time it is sent
    assert s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    log = np.load(out / "log.npz")
    seen = log["obstacle_position"][:, 0]
    at_centre = np.linalg.norm(seen - [0.30, -0.12, 0.19], axis=1) < 1e-9
    # the NaN readings never reached the controller: it saw the sphere where it was sent, or,
    # before any reading came, nowhere near (a slot not yet seen waits far away)
    assert np.all(at_centre | (np.linalg.norm(seen, axis=1) > 100)) and at_centre.mean() > 0.9
