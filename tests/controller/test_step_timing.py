"""A loose wall-clock check of the control step (real figures: bench/control_step.py)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from controller.controller import CartesianController
from controller.pose_path import PosePath
from geometry.spheres import Spheres


@pytest.mark.timing
def test_control_step_median_well_under_the_period(robot_cfg, panda):
    ctrl = CartesianController(robot_cfg, panda, safety_margin=0.02)
    q = np.array(robot_cfg.impedance.posture)
    ctrl.dyn.update(q, np.zeros(7))
    start = ctrl.dyn.tcp_pose
    goal = start + np.r_[0.1, 0.1, -0.1, 0, 0, 0, 0]
    ctrl.set_path(PosePath.from_waypoints(np.array([start, goal]), robot_cfg.timing))
    tcp = ctrl.dyn.tcp_position
    # two spheres within the influence distance of the links (distance rows in the QP) but
    # beyond the margin: the nominal step. (At 0.15 m the second came within 4.8 mm of a link,
    # so every step fell back to the relaxed QP: this timed the fallback, not the step.)
    obs = Spheres(
        np.array([tcp + [0.0, 0.2, 0.0], tcp + [0.0, -0.2, 0.1]]),
        np.zeros((2, 3)), np.zeros((2, 3)), np.array([0.04, 0.04]),
    )  # fmt: skip
    times, fallbacks = [], 0
    for _ in range(500):
        t0 = time.perf_counter()
        info = ctrl.step(q, np.zeros(7), obs)
        times.append(time.perf_counter() - t0)
        fallbacks += info.fallback
    assert np.all(np.isfinite(info.tau))
    assert info.n_pairs > 0 and fallbacks == 0
    median_us = float(np.median(times)) * 1e6
    print(f"\ncontrol step median {median_us:.0f} us (loose bound 5000 us)")
    assert median_us < 5000
