"""The step's fused arithmetic (controller.step_arithmetic, kernels.fill_problem) is its parts
called one by one, to the bit: the impedance torque, the capsule-sphere pairs, the table's
distances and every array of the safety QP, on random states, with spheres apart, overlapping
and absent; and RobotDynamics' in-place reads are Pinocchio's own."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from controller.constraints import (
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleDistance,
    StepContext,
    TableClearance,
    TorqueLimit,
)
from controller.dynamics import RobotDynamics
from controller.impedance import ImpedanceLaw
from controller.link_distances import LinkDistances
from controller.path_timing import CartesianCommand
from controller.safety_qp import SafetyQP
from controller.step_arithmetic import FILLED, NOT_FINITE, StepArithmetic
from geometry.spheres import Spheres

QP_ARRAYS = ("H", "g", "C", "l", "u", "l_box", "u_box")


def _parts(panda, cfg, distance: bool = True):
    dyn = RobotDynamics(panda)
    ld = LinkDistances(panda, cfg.capsules)
    table = TableClearance(cfg.qp, ld, cfg.qp.table_height)
    cons = [TorqueLimit(cfg), JointPositionLimit(cfg), JointVelocityLimit(cfg),
            *([ObstacleDistance(cfg.qp, ld)] if distance else []), table]  # fmt: skip
    qp = SafetyQP(7, 7 + cfg.qp.max_distance_rows + table.n_rows, cfg.qp, cons)
    return dyn, ld, table, qp


def _state(rng, cfg, dyn, ld, overlap: bool):
    lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
    dyn.update(rng.uniform(lo + 0.1, hi - 0.1), rng.uniform(-0.8, 0.8, 7))
    ld.place(dyn)
    k = int(rng.integers(0, 5))
    caps = rng.integers(0, len(cfg.capsules), size=k)
    centres = ld.a_world[caps] + rng.normal(scale=0.01 if overlap else 0.12, size=(k, 3))
    obs = Spheres(centres, rng.normal(scale=0.2, size=(k, 3)), rng.normal(scale=0.5, size=(k, 3)),
                  rng.uniform(0.03, 0.08, size=k))  # fmt: skip
    tcp = dyn.tcp_position
    quat = rng.normal(size=4)
    cmd = CartesianCommand(tcp + rng.normal(scale=0.02, size=3), quat / np.linalg.norm(quat),
                           *rng.normal(scale=0.1, size=(4, 3)), 0.0, 0.0, False)  # fmt: skip
    tau_prev = dyn.nle + rng.normal(scale=0.5, size=7)
    return obs, cmd, np.clip(tau_prev, -np.array(cfg.torque_limit), cfg.torque_limit)


def test_fill_problem_equals_the_constraints_filled_one_by_one(panda, robot_cfg):
    """SafetyQP.fill (one compiled call) and assemble + objective (each constraint's own kernel)
    leave the same QP, step after step (rows freed as the pairs come and go)."""
    rng = np.random.default_rng(3)
    dyn, ld, table, fused = _parts(panda, robot_cfg)
    one_by_one = SafetyQP(7, fused.n_rows, robot_cfg.qp, fused.constraints)
    assert fused.fused is not None
    rows_seen = set()
    for i in range(300):
        obs, _, tau_prev = _state(rng, robot_cfg, dyn, ld, overlap=i % 3 == 0)
        pairs = ld.compute(obs, robot_cfg.qp.influence_distance, robot_cfg.qp.max_distance_rows)
        table.update()
        ctx = StepContext(dyn, tau_prev, obs, pairs, 0.033)
        tau_imp = tau_prev + rng.normal(scale=3.0, size=7)
        metric = None if i % 5 == 0 else np.diag(rng.uniform(0.0, 5.0, 7))
        fused.fill(ctx, tau_imp, metric)
        one_by_one.assemble(ctx)
        one_by_one.objective(ctx, tau_imp, metric)
        for name in QP_ARRAYS:
            mine, theirs = getattr(fused.strict, name), getattr(one_by_one.strict, name)
            assert np.array_equal(mine, theirs), (i, name)
        assert fused.rows_used == one_by_one.rows_used
        rows_seen.add(fused.rows_used)
    assert len(rows_seen) > 5  # rows came and went


@pytest.mark.parametrize("distance", [True, False])
def test_arm_step_equals_its_parts(panda, robot_cfg, distance):
    """StepArithmetic.run against ImpedanceLaw.torque, LinkDistances.place and compute,
    TableClearance.update and SafetyQP.fill, with no spheres, spheres apart and overlapping;
    with the obstacle barrier and without it (the pairs measured, not constrained)."""
    rng = np.random.default_rng(4)
    dyn, ld, _, qp = _parts(panda, robot_cfg, distance)
    _, ld_ref, table_ref, qp_ref = _parts(panda, robot_cfg, distance)
    imp, imp_ref = ImpedanceLaw(robot_cfg.impedance), ImpedanceLaw(robot_cfg.impedance)
    arithmetic = StepArithmetic(imp, ld, qp, robot_cfg.qp)
    arithmetic.warm_up(dyn)
    influence, rows = robot_cfg.qp.influence_distance, robot_cfg.qp.max_distance_rows
    overlapping = 0
    for i in range(300):
        obs, cmd, tau_prev = _state(rng, robot_cfg, dyn, ld, overlap=i % 3 == 0)
        ar = arithmetic.run(dyn, cmd, obs, tau_prev, 0.033)
        tau = imp_ref.torque(dyn, cmd)
        ld_ref.place(dyn)
        pairs = ld_ref.compute(obs, influence, rows)
        clearance = table_ref.update()
        qp_ref.fill(StepContext(dyn, tau_prev, obs, pairs, 0.033), tau, imp_ref.task_metric)
        assert ar.status == FILLED
        assert np.array_equal(ar.tau_imp, tau)
        assert np.array_equal(imp.error, imp_ref.error)
        assert np.array_equal(imp.task_metric, imp_ref.task_metric)
        assert np.array_equal(ld.a_world, ld_ref.a_world)
        assert np.array_equal(ld.capsule_rotation, ld_ref.capsule_rotation)
        for field in ("capsule", "obstacle", "distance", "link_point", "normal"):
            assert np.array_equal(getattr(ar.pairs, field), getattr(pairs, field)), (i, field)
        assert ar.pairs.min_distance == pairs.min_distance
        assert ar.table_clearance == clearance
        for name in QP_ARRAYS:
            mine, theirs = getattr(qp.strict, name), getattr(qp_ref.strict, name)
            assert np.array_equal(mine, theirs), (i, name)
        assert qp.rows_used == qp_ref.rows_used
        assert (qp._distance_rows, qp._table_rows) == (qp_ref._distance_rows, qp_ref._table_rows)
        overlapping += bool(len(pairs.distance) and pairs.min_distance <= 0.0)
    assert overlapping > 20  # python-fcl's path was taken


def test_a_non_finite_command_leaves_the_qp_unfilled(panda, robot_cfg):
    rng = np.random.default_rng(5)
    dyn, ld, _, qp = _parts(panda, robot_cfg)
    arithmetic = StepArithmetic(ImpedanceLaw(robot_cfg.impedance), ld, qp, robot_cfg.qp)
    obs, cmd, tau_prev = _state(rng, robot_cfg, dyn, ld, overlap=False)
    before = {name: getattr(qp.strict, name).copy() for name in QP_ARRAYS}
    ar = arithmetic.run(dyn, cmd._replace(position=np.full(3, np.nan)), obs, tau_prev, 0.033)
    assert ar.status == NOT_FINITE
    for name in QP_ARRAYS:
        assert np.array_equal(getattr(qp.strict, name), before[name]), name


def test_dynamics_reads_are_pinocchios_own(panda, robot_cfg):
    """The frame placements' view, the TCP's pose and its Jacobian equal what the bindings give
    (getFrameJacobian LOCAL_WORLD_ALIGNED), to the bit."""
    rng = np.random.default_rng(6)
    dyn = RobotDynamics(panda)
    lo, hi = np.array(robot_cfg.position_min), np.array(robot_cfg.position_max)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(50):
        dyn.update(rng.uniform(lo, hi), rng.uniform(-1.0, 1.0, 7))
        for f in range(panda.model.nframes):
            placement = dyn.data.oMf[f]
            assert np.array_equal(dyn.frames[f, :9], placement.rotation.ravel(order="F"))
            assert np.array_equal(dyn.frames[f, 9:], placement.translation)
        tcp = dyn.data.oMf[panda.tcp_frame_id]
        assert np.array_equal(dyn.tcp_position, tcp.translation)
        assert np.array_equal(dyn.tcp_rotation, tcp.rotation)
        J = pin.getFrameJacobian(panda.model, dyn.data, panda.tcp_frame_id, lwa)
        np.testing.assert_array_equal(dyn.J_tcp, J)
        np.testing.assert_array_equal(dyn.J_world, dyn.data.J)
        np.testing.assert_array_equal(dyn.M, np.triu(dyn.data.M) + np.triu(dyn.data.M, 1).T)
