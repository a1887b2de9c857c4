"""A live obstacle feed in MuJoCo (run-controller --realtime --obstacles-from): the spheres a
perception process sends are the scene's, planned and controlled round; the run keeps its
margin from them and succeeds. On the wall clock, so it runs alone (marker realtime)."""

from __future__ import annotations

import json
import socket
import threading

import numpy as np
import pytest

from app.cli import run_controller
from robots.live_obstacles import send_spheres

pytestmark = pytest.mark.realtime
CENTRE, RADIUS = (0.30, -0.12, 0.19), 0.05  # grasp_static_obstacle's sphere


def test_spheres_from_a_feed_are_the_worlds_and_are_kept_clear_of(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    stop = threading.Event()

    def publish() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            while not stop.wait(0.01):
                send_spheres(("127.0.0.1", port), [(0, CENTRE, (0.0, 0.0, 0.0), RADIUS)], sock=s)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    out = tmp_path / "run"
    try:
        rc = run_controller(["--scenario", "grasp_free", "--realtime", "--quiet", "--no-video",
                             "--out", str(out), "--obstacles-from", f"127.0.0.1:{port}",
                             "--obstacle-slots", "1"])  # fmt: skip
    finally:
        stop.set()
        thread.join(2)
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    print(f"\nperceived sphere: {s['live_obstacles']}, clearance {s['min_clearance_m']}, "
          f"replans {s['planner']['replans']}")  # fmt: skip
    assert s["success"] and s["collisions"] == 0
    assert s["live_obstacles"]["received"] > 100 and s["obstacle_radius_m"] == [RADIUS]
    assert s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    log = np.load(out / "log.npz")
    np.testing.assert_allclose(log["obstacle_position"][-1, 0], CENTRE)
    assert s["planner"]["replans"] >= 1  # the free skill's path went round the perceived sphere
