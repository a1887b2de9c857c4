"""The control step fails safe: barriers that cannot hold give way with the joint and torque
limits kept, hard limits that disagree brake within the torque window (each counted), a NaN state
never leaks."""

from __future__ import annotations

import numpy as np
import pytest

from controller.controller import CartesianController
from controller.pose_path import PosePath
from controller.safety_qp import RELAXED, TABLE_WEIGHT
from controller.slack_qp import QPSettings, SlackQP
from geometry.spheres import Spheres


def _controller(robot_cfg, panda, q):
    ctrl = CartesianController(robot_cfg, panda, safety_margin=0.03)
    ctrl.dyn.update(q, np.zeros(7))
    start = ctrl.dyn.tcp_pose
    goal = start + np.r_[0.1, 0.0, -0.1, 0, 0, 0, 0]
    ctrl.set_path(PosePath.from_waypoints(np.array([start, goal]), robot_cfg.timing))
    return ctrl


def test_obstacle_inside_the_margin_falls_back_within_limits(robot_cfg, panda):
    q = np.array(robot_cfg.impedance.posture)
    dq = np.array([0.0, 0.4, 0.0, -0.4, 0.0, 0.3, 0.0])
    ctrl = _controller(robot_cfg, panda, q)
    ctrl.step(q, dq, Spheres.empty())
    tau_prev = ctrl.tau_prev.copy()
    # a sphere appears overlapping the hand, approaching it: no torque in the 1 Nm window
    # keeps the barrier, so the barriers give way (the joint and torque limits hard)
    tcp = ctrl.dyn.tcp_position
    v = -1.0 * np.ones((1, 3))
    obs = Spheres(tcp[None] + [0.0, 0.0, 0.02], v, np.zeros((1, 3)), np.array([0.05]))
    info = ctrl.step(q, dq, obs)
    assert info.fallback and ctrl.counters.qp_fallbacks == 1
    assert ctrl.counters.fallback_reasons == {RELAXED: 1}
    assert info.relaxed and ctrl.counters.relaxed == 1
    assert np.all(np.isfinite(info.tau))
    assert np.all(np.abs(info.tau) <= np.array(robot_cfg.torque_limit))
    assert np.all(np.abs(info.tau - tau_prev) <= robot_cfg.torque_rate_limit * 1e-3 + 1e-9)
    # it violates the obstacle barrier rows less than braking would, and no joint bound at all
    dyn, rows = ctrl.dyn, ctrl.qp._distance_rows
    G, lower = ctrl.qp.C[rows], ctrl.qp.l[rows]
    brake = ctrl.brake_torque(ctrl.torque_limit.bounds(tau_prev))
    sent, braked = (np.linalg.solve(dyn.M, t - dyn.nle) for t in (info.tau, brake))
    assert np.min(G @ sent - lower) > np.min(G @ braked - lower) + 0.1
    assert np.all(sent >= ctrl.qp.l_box - 1e-6) and np.all(sent <= ctrl.qp.u_box + 1e-6)
    print(
        f"\nbarrier violation: relaxed {-np.min(G @ sent - lower):.2f}, braking "
        f"{-np.min(G @ braked - lower):.2f} m/s^2"
    )


def test_nan_state_is_counted_and_never_reaches_the_robot(robot_cfg, panda):
    q = np.array(robot_cfg.impedance.posture)
    ctrl = _controller(robot_cfg, panda, q)
    good = ctrl.step(q, np.zeros(7), Spheres.empty())
    bad = ctrl.step(np.full(7, np.nan), np.zeros(7), Spheres.empty())
    assert ctrl.counters.numerical_faults == 1
    assert np.all(np.isfinite(bad.tau))
    np.testing.assert_allclose(bad.tau, good.tau)  # holds the last valid torque


def test_free_step_follows_the_impedance_torque(robot_cfg, panda):
    """Without anything binding, the filter passes the impedance torque through (no fallback)."""
    q = np.array(robot_cfg.impedance.posture)
    ctrl = _controller(robot_cfg, panda, q)
    for _ in range(50):
        info = ctrl.step(q, np.zeros(7), Spheres.empty())
        assert not info.fallback
    assert ctrl.counters.qp_fallbacks == 0


def test_a_relaxed_episode_starts_warm_and_agrees_with_a_cold_solve(robot_cfg, panda):
    """Held 2 cm inside an overlapping sphere, step after step the barriers give way; from the
    second step on the slack QP starts from its last solution (the strict QP no longer tried),
    to the same answer as a fresh solve of the same problem."""
    q = np.array(robot_cfg.impedance.posture)
    ctrl = _controller(robot_cfg, panda, q)
    tcp = ctrl.dyn.tcp_position
    obs = Spheres(tcp[None] + [0.0, 0.0, 0.02], np.zeros((1, 3)), np.zeros((1, 3)),
                        np.array([0.05]))  # fmt: skip
    qp = ctrl.qp
    main = qp.main
    c = robot_cfg.qp
    settings = QPSettings(c.eps_abs, c.eps_primal_infeasible, c.max_iter, c.max_iter_inner)
    iterations = np.zeros((2, 8), dtype=int)  # warm (as run), cold
    strict_solves = []
    for k in range(8):
        warm = main.violation._warm
        before = qp.strict.iterations, qp.strict.cold_starts
        info = ctrl.step(q, np.zeros(7), obs)
        assert info.relaxed and warm == (k > 0)
        given = float(np.max(main.slacks))
        strict_solves.append((qp.strict.iterations, qp.strict.cold_starts) != before)
        nv = main.nv
        cold = SlackQP(nv, main.n_rows, settings, slacks=2)
        H, g = main.polish.H, main.polish.g
        ok, ddq, slack = cold.solve(H, g, qp.C, qp.l, qp.u, qp.l_box, qp.u_box,
                                    [qp._distance_rows, qp._table_rows],
                                    (1.0, TABLE_WEIGHT))  # fmt: skip
        assert ok and slack == pytest.approx(given, rel=1e-4)
        np.testing.assert_allclose(info.tau, ctrl.dyn.M @ ddq + ctrl.dyn.nle, atol=1e-3)
        iterations[:, k] = main.iterations, cold.iterations
    print(f"\nslack QP iterations, warm {iterations[0].tolist()}, cold {iterations[1].tolist()}")
    assert strict_solves[0] and not any(strict_solves[1:])


def test_joint_limits_and_torque_window_in_conflict_brake_within_the_window(robot_cfg, panda):
    """A joint driven past its velocity margin with the torque window too narrow to turn it back
    this step: no torque satisfies the hard rows, so the braking QP answers (damping with the
    joint bounds soft): within the torque window, decelerating the joint, counted with
    ProxSuite's status."""
    q = np.array(robot_cfg.impedance.posture)
    dq = np.zeros(7)
    dq[6] = 2.55  # over the QP's 0.9 x 2.61 rad/s: its velocity bound asks for ddq_7 <= -10
    ctrl = _controller(robot_cfg, panda, q)
    ctrl.step(q, dq, Spheres.empty())
    ctrl.dyn.update(q, dq)
    ctrl.tau_prev = ctrl.dyn.nle + np.r_[np.zeros(6), 6.0]  # accelerating joint 7 hard
    tau_prev = ctrl.tau_prev.copy()
    info = ctrl.step(q, dq, Spheres.empty())
    assert info.fallback and not info.relaxed
    reason = next(iter(ctrl.counters.fallback_reasons))
    assert reason.startswith("PROXQP_") and ctrl.counters.braked_by_clipping == 0
    assert np.all(np.abs(info.tau - tau_prev) <= robot_cfg.torque_rate_limit * 1e-3 + 1e-9)
    ddq = np.linalg.solve(ctrl.dyn.M, info.tau - ctrl.dyn.nle)
    ddq_before = np.linalg.solve(ctrl.dyn.M, tau_prev - ctrl.dyn.nle)
    assert ddq[6] < ddq_before[6] - 1.0  # turning back as fast as the window allows
