"""The safety QP (ProxSuite) agrees with a second solver (quadprog via qpsolvers)."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from controller.constraints import (
    INF,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleDistance,
    StepContext,
    TorqueLimit,
)
from controller.dynamics import RobotDynamics
from controller.link_distances import LinkDistances
from controller.safety_qp import SafetyQP
from geometry.spheres import Spheres


def _random_problem(rng, panda, cfg, dyn, distances):
    lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
    q = rng.uniform(lo + 0.1, hi - 0.1)
    dq = rng.uniform(-0.8, 0.8, 7)
    dyn.update(q, dq)
    distances.place(dyn)
    # obstacles near random capsules, some inside the influence distance
    k = int(rng.integers(1, 5))
    caps = rng.integers(0, len(cfg.capsules), size=k)
    centres = distances.a_world[caps] + rng.normal(scale=0.12, size=(k, 3))
    radius = rng.uniform(0.03, 0.08, size=k)
    obs = Spheres(
        centres, rng.normal(scale=0.2, size=(k, 3)), rng.normal(scale=0.5, size=(k, 3)), radius
    )
    pairs = distances.compute(obs, cfg.qp.influence_distance, cfg.qp.max_distance_rows)
    tau_prev = dyn.nle + rng.normal(scale=0.5, size=7)
    tau_imp = tau_prev + rng.normal(scale=3.0, size=7)
    ctx = StepContext(
        dyn, np.clip(tau_prev, -np.array(cfg.torque_limit), cfg.torque_limit), obs, pairs, 0.02
    )
    return ctx, tau_imp


def _quadprog_solution(qp: SafetyQP, ctx: StepContext, tau_imp, task_metric, shrink: float = 0.0):
    """The same QP by quadprog; `shrink` tightens every bound (a strict-feasibility probe)."""
    H, g = qp.objective(ctx, tau_imp, task_metric)
    rows = [], []
    for C, lo, hi in zip(qp.C, qp.l, qp.u, strict=True):
        if hi < INF / 2:
            rows[0].append(C)
            rows[1].append(hi - shrink)
        if lo > -INF / 2:
            rows[0].append(-C)
            rows[1].append(-lo - shrink)
    G, h = np.array(rows[0]), np.array(rows[1])
    return qpsolvers.solve_qp(
        H, g, G, h, lb=qp.l_box + shrink, ub=qp.u_box - shrink, solver="quadprog"
    )


def test_proxsuite_matches_quadprog_on_200_feasible_problems(panda, robot_cfg):
    cfg = robot_cfg
    rng = np.random.default_rng(42)
    dyn = RobotDynamics(panda)
    distances = LinkDistances(panda, cfg.capsules)
    cons = [
        TorqueLimit(cfg),
        JointPositionLimit(cfg),
        JointVelocityLimit(cfg),
        ObstacleDistance(cfg.qp, distances),
    ]
    # the production settings, with a larger iteration budget: these 200 problems are unrelated to
    # each other, so the warm start the control loop relies on does not help here
    qp_cfg = cfg.qp.model_copy(update={"max_iter": 200, "max_iter_inner": 200})
    qp = SafetyQP(7, 7 + cfg.qp.max_distance_rows, qp_cfg, cons)
    compared, worst, with_rows, active = 0, 0.0, 0, 0
    for _ in range(2000):
        ctx, tau_imp = _random_problem(rng, panda, cfg, dyn, distances)
        task_metric = (
            ctx.dyn.J_tcp.T
            @ np.linalg.inv(ctx.dyn.J_tcp @ np.linalg.solve(ctx.dyn.M, ctx.dyn.J_tcp.T))
            @ ctx.dyn.J_tcp
        )
        sol = qp.solve(ctx, tau_imp, task_metric)
        ref = _quadprog_solution(qp, ctx, tau_imp, task_metric)
        # a feasible draw has a strictly feasible point (1e-3 inside every bound); infeasible and
        # degenerate (single-vertex) draws are not part of the comparison
        if ref is None or _quadprog_solution(qp, ctx, tau_imp, task_metric, shrink=1e-3) is None:
            continue
        assert sol.ok, f"ProxSuite failed ({sol.status}) on a problem quadprog solved"
        tau_ref = ctx.dyn.M @ ref + ctx.dyn.nle
        worst = max(
            worst, float(np.max(np.abs(sol.tau - tau_ref))), float(np.max(np.abs(sol.ddq - ref)))
        )
        with_rows += len(ctx.pairs.distance) > 0
        active += not np.allclose(sol.tau, tau_imp, atol=1e-6)
        compared += 1
        if compared == 200:
            break
    print(
        f"\n{compared} problems ({with_rows} with distance rows, {active} constrained): "
        f"worst |tau - tau_ref|, |ddq - ddq_ref| = {worst:.2e}"
    )
    assert compared == 200
    assert with_rows > 50 and active > 50  # the comparison covers constrained problems
    assert worst <= 1e-5


def _at_posture(panda, robot_cfg):
    """(QP, context, impedance torque) at the posture at rest, no obstacle: nothing binds."""
    dyn = RobotDynamics(panda)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    distances = LinkDistances(panda, robot_cfg.capsules)
    distances.place(dyn)
    cons = [TorqueLimit(robot_cfg), JointPositionLimit(robot_cfg), JointVelocityLimit(robot_cfg)]
    qp = SafetyQP(7, 7 + robot_cfg.qp.max_distance_rows, robot_cfg.qp, cons)
    obs = Spheres.empty()
    ctx = StepContext(dyn, dyn.nle.copy(), obs, distances.compute(obs, 0.15, 24), 0.02)
    return qp, ctx, dyn.nle + 0.3


def test_qp_returns_impedance_torque_when_nothing_binds(panda, robot_cfg):
    qp, ctx, tau_imp = _at_posture(panda, robot_cfg)
    sol = qp.solve(ctx, tau_imp)
    assert sol.ok
    np.testing.assert_allclose(sol.tau, tau_imp, atol=1e-6)


def test_forced_infeasible_rows_make_proxsuite_fail_and_the_next_solve_recovers(panda, robot_cfg):
    """The fault injection's contradictory rows: ProxSuite reports no solution (ok False, not
    PROXQP_SOLVED); the next ordinary solve is the impedance torque again."""
    qp, ctx, tau_imp = _at_posture(panda, robot_cfg)
    assert qp.solve(ctx, tau_imp).ok
    bad = qp.solve(ctx, tau_imp, infeasible=True)
    assert not bad.ok and bad.status != "PROXQP_SOLVED"
    sol = qp.solve(ctx, tau_imp)
    assert sol.ok
    np.testing.assert_allclose(sol.tau, tau_imp, atol=1e-6)


@pytest.mark.parametrize("jump", [5.0, -5.0])
def test_torque_rate_limit_binds(panda, robot_cfg, jump):
    dyn = RobotDynamics(panda)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    cons = [TorqueLimit(robot_cfg)]
    qp = SafetyQP(7, 7, robot_cfg.qp, cons)
    obs = Spheres.empty()
    distances = LinkDistances(panda, robot_cfg.capsules)
    distances.place(dyn)
    ctx = StepContext(dyn, dyn.nle.copy(), obs, distances.compute(obs, 0.15, 24), 0.02)
    sol = qp.solve(ctx, dyn.nle + jump)
    assert sol.ok
    change = np.abs(sol.tau - dyn.nle)
    assert np.all(change <= 1.0 + 1e-6)  # 1000 Nm/s * 1 ms
    assert np.max(change) == pytest.approx(1.0, abs=1e-6)


def _drive_to_the_velocity_limits(panda, cfg, push: np.ndarray, steps: int = 1000) -> np.ndarray:
    """The joints pushed at `push` rad/s^2 (far beyond what the limits allow) by the impedance
    torque, filtered by the QP and integrated by Pinocchio at 1 kHz from rest at the posture:
    each step's |dq| / the URDF velocity limit."""
    import pinocchio as pin

    dyn = RobotDynamics(panda)
    distances = LinkDistances(panda, cfg.capsules)
    cons = [TorqueLimit(cfg), JointPositionLimit(cfg), JointVelocityLimit(cfg)]
    qp = SafetyQP(7, 7 + cfg.qp.max_distance_rows, cfg.qp, cons)
    obs = Spheres.empty()
    q, dq = np.array(cfg.impedance.posture), np.zeros(7)
    data = panda.model.createData()
    dyn.update(q, dq)
    tau_prev = dyn.nle.copy()
    speed = []
    for _ in range(steps):
        dyn.update(q, dq)
        distances.place(dyn)
        ctx = StepContext(dyn, tau_prev, obs, distances.compute(obs, 0.15, 24), 0.03)
        sol = qp.solve(ctx, dyn.M @ push + dyn.nle)
        assert sol.ok or sol.braked, sol.status
        tau = np.clip(sol.tau, *TorqueLimit(cfg).bounds(tau_prev))
        dq = dq + 1e-3 * pin.aba(panda.model, data, q, dq, tau)
        q = q + 1e-3 * dq
        tau_prev = tau
        speed.append(np.abs(dq) / np.array(cfg.velocity_limit))
    return np.array(speed)


def test_joints_driven_to_their_velocity_limits_stop_short_of_them(panda, robot_cfg):
    """The velocity barrier leaves room for the torque rate (1 Nm per ms) to take an
    acceleration back before the limit: every joint pushed at once, in random directions, as
    hard as the QP lets it, stays within its URDF velocity limit."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(6):
        push = 500.0 * rng.choice([-1.0, 1.0], size=7)
        speed = _drive_to_the_velocity_limits(panda, robot_cfg, push, steps=600)
        worst = max(worst, float(speed.max()))
    print(f"\nlargest |dq| / limit {worst:.3f}")
    assert worst > 0.8  # they did run up to the limits
    assert worst <= 1.0
