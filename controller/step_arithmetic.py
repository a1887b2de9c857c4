"""The control step's arithmetic between its library calls, in one compiled call.

After Pinocchio (controller.dynamics) and the timing (controller.path_timing), a step computes
the impedance torque (kernels.impedance_step), places the capsules (kernels.capsule_ends),
measures the capsule-sphere pairs (kernels.near_pairs) and the capsules' heights above the
table (kernels.table_distances), and fills the safety QP (kernels.fill_problem). Each is the
kernel its module documents and tests; `arm_step` calls them in that order inside one compiled
function, so that the step crosses into compiled code once for all of them instead of once
each with Python between. A step stops before filling the QP, leaving it to the caller, when
the impedance torque is not finite or a pair's shapes overlap (python-fcl's signed distance
first: controller.link_distances).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from controller.constraints import StepContext
from controller.dynamics import RobotDynamics
from controller.impedance import ImpedanceLaw
from controller.kernels import (
    all_finite,
    capsule_ends,
    fill_problem,
    impedance_step,
    near_pairs,
    table_distances,
)
from controller.link_distances import TOUCHING, DistancePairs, LinkDistances
from controller.path_timing import CartesianCommand
from controller.robot_config import QPConfig
from controller.safety_qp import SafetyQP
from geometry.spheres import Spheres

FILLED = 0  # the QP is filled: solve it
OVERLAP = 1  # a pair's shapes overlap: its signed distance first, then fill
NOT_FINITE = 2  # the impedance torque is not finite: no QP this step
TOO_MANY = 3  # the rows do not fit the QP (the caller's own fill says how many)


@njit(cache=True)
def arm_step(J_tcp, M, nle, q, dq, p, R, p_d, quat_d, v_d, w_d, a_d, al_d, K, zeta, Kn, Dn,
             posture, damping, error, task_metric, frames, frame_ids, a_local, b_local,
             local_rot, cap_radius, centre, obs_radius, influence, max_pairs, per_obstacle,
             table_caps, table_height, table_point, table_dist, J, dJ, tau_prev, weight,
             tau_max, torque_step, pos_lo, pos_hi, pos_k1, pos_k2, vel, vel_gain, torque_rate,
             joint_count, v_obs, a_obs, margin, k1, k2, table_ncols, table_influence,
             table_params, H, g, C, lo, hi, l_box, u_box, rows_used, layout,
             distance_rows):  # fmt: skip
    """impedance_step, capsule_ends, near_pairs, table_distances and fill_problem in turn (their
    arguments, in their order). Returns (status, tau_imp, a, b, capsule rotations, capsule,
    obstacle, distance, link point, normal, smallest distance, smallest table distance); the
    QP is filled (layout: fill_problem's) only with status FILLED, with the pairs' barrier rows
    only if `distance_rows` (else the pairs are measured, not constrained). The pairs are
    those inside `influence`, except with status OVERLAP: then the broad phase's as they are
    (the closest pair kept for the clearance), for python-fcl to finish."""
    tau = impedance_step(J_tcp, M, nle, q, dq, p, R, p_d, quat_d, v_d, w_d, a_d, al_d, K, zeta,
                         Kn, Dn, posture, damping, error, task_metric)  # fmt: skip
    a, b, rot = capsule_ends(frames, frame_ids, a_local, b_local, local_rot)
    if centre.shape[0] > 0:
        caps, obst, dist, point, normal = near_pairs(
            a, b, cap_radius, centre, obs_radius, influence, max_pairs, per_obstacle
        )
        smallest = dist[0]
    else:
        caps = obst = np.zeros(0, dtype=np.int64)
        dist = np.zeros(0)
        point = normal = np.zeros((0, 3))
        smallest = np.inf
    table_min = np.inf
    if table_caps.shape[0] > 0:
        table_min = table_distances(a, b, table_caps, cap_radius, table_height, table_point,
                                    table_dist)  # fmt: skip
    if dist.shape[0] > 0 and smallest <= TOUCHING:
        status = OVERLAP
    else:
        m = 0
        while m < dist.shape[0] and dist[m] < influence:  # closest first
            m += 1
        caps, obst, dist, point, normal = caps[:m], obst[:m], dist[:m], point[:m], normal[:m]
        status = FILLED if all_finite(tau) else NOT_FINITE
    r = caps.shape[0] if distance_rows else 0
    if status == FILLED and not fill_problem(
        M, nle, q, dq, J, dJ, tau_prev, tau, task_metric, weight, tau_max, torque_step, pos_lo,
        pos_hi, pos_k1, pos_k2, vel, vel_gain, torque_rate, joint_count, caps[:r], obst[:r],
        point[:r], normal[:r], dist[:r], v_obs, a_obs, margin, k1, k2, table_ncols, table_point,
        table_dist, table_influence, table_params, H, g, C, lo, hi, l_box, u_box, rows_used,
        layout,
    ):  # fmt: skip
        status = TOO_MANY
    return status, tau, a, b, rot, caps, obst, dist, point, normal, smallest, table_min


@dataclass
class Arithmetic:
    """What `StepArithmetic.run` leaves for the rest of the step."""

    status: int  # FILLED (the QP ready to solve) or NOT_FINITE
    tau_imp: np.ndarray
    pairs: DistancePairs  # inside the influence distance (FILLED), else the broad phase's
    table_clearance: float


class StepArithmetic:
    """Runs `arm_step` on the controller's own objects: their arrays and parameters."""

    def __init__(self, impedance: ImpedanceLaw, distances: LinkDistances, qp: SafetyQP,
                 cfg: QPConfig) -> None:  # fmt: skip
        fused = qp.fused
        if fused is None:
            raise ValueError("StepArithmetic: the safety QP's constraints are not the controller's")
        self.impedance, self.distances, self.qp = impedance, distances, qp
        self.torque, self.position, self.velocity, distance, table = fused
        self.influence = cfg.influence_distance
        self.max_pairs = cfg.max_distance_rows
        n_caps = len(distances.radius)
        per = cfg.max_pairs_per_obstacle
        self.per_obstacle = n_caps if per is None else per
        # the table's rows as the QP fills them, and which capsules it measures, how high
        (self.table_ncols, self.table_point, self.table_dist, self.table_influence,
         self.table_params) = qp.table_fill  # fmt: skip
        self.table_caps = self.table_ncols if table is None else table.capsules
        self.table_height = 0.0 if table is None else table.height
        self.k1, self.k2 = qp.barrier_gains
        self.distance_rows = distance is not None
        self.joint_count = distances.joint_count
        self.weight = qp.task_weight
        self._out = self._outputs()

    def warm_up(self, dyn: RobotDynamics) -> None:
        """Compile `arm_step` for the arrays `run` will hand it (or load it from numba's cache)
        now, not in the first control step: one call, with and without a sphere, writing into
        copies of the arrays it fills."""
        z3, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        cmd = CartesianCommand(dyn.tcp_position.copy(), quat, z3, z3, z3, z3, 0.0, 0.0, False)
        for obstacles in (Spheres.empty(), Spheres.at_rest(np.array([[9.0, 9.0, 9.0]]), 0.05)):
            outputs = tuple(a.copy() for a in self._outputs())
            self._call(dyn, cmd, obstacles, dyn.nle.copy(), 0.03, outputs)

    def _outputs(self) -> tuple[np.ndarray, ...]:
        """The arrays `arm_step` writes: the pose error and J^T Lambda J, the table's points
        and distances, the strict QP's H, g, C, l, u, l_box, u_box and its layout."""
        imp, s = self.impedance, self.qp.strict
        return (imp.error, imp.task_metric, self.table_point, self.table_dist, s.H, s.g, s.C,
                s.l, s.u, s.l_box, s.u_box, self.qp.layout)  # fmt: skip

    def _call(self, dyn: RobotDynamics, cmd: CartesianCommand, obstacles: Spheres,
              tau_prev: np.ndarray, margin: float,
              outputs: tuple[np.ndarray, ...]) -> tuple:  # fmt: skip
        imp, ld = self.impedance, self.distances
        tq, ps, vl = self.torque, self.position, self.velocity
        error, metric, t_point, t_dist, H, g, C, lo, hi, l_box, u_box, layout = outputs
        return arm_step(
            dyn.J_tcp, dyn.M, dyn.nle, dyn.q, dyn.dq, dyn.tcp_position, dyn.tcp_rotation,
            cmd.position, cmd.quat, cmd.lin_vel, cmd.ang_vel, cmd.lin_acc, cmd.ang_acc, imp.K,
            imp.zeta, imp.Kn, imp.Dn, imp.posture, imp.singular_damping, error, metric,
            dyn.frames, ld.frame_ids, ld.a_local, ld.b_local, ld.local_rot, ld.radius,
            obstacles.position, obstacles.radius, self.influence, self.max_pairs,
            self.per_obstacle, self.table_caps, self.table_height, t_point, t_dist, dyn.J_world,
            dyn.dJ_world, tau_prev, self.weight, tq.tau_max, tq.step, ps.lo, ps.hi, ps.k1,
            ps.k2, vl.v, vl.gain, vl.rate, self.joint_count, obstacles.velocity,
            obstacles.acceleration, margin, self.k1, self.k2, self.table_ncols,
            self.table_influence, self.table_params, H, g, C, lo, hi, l_box, u_box,
            self.qp.rows_used, layout, self.distance_rows,
        )  # fmt: skip

    def run(self, dyn: RobotDynamics, cmd: CartesianCommand, obstacles: Spheres,
            tau_prev: np.ndarray, margin: float) -> Arithmetic:  # fmt: skip
        """The step's arithmetic; with status FILLED the safety QP is ready to solve."""
        ld, qp = self.distances, self.qp
        (status, tau, ld.a_world, ld.b_world, rot, caps, obst, dist, point, normal, smallest,
         table_min) = self._call(dyn, cmd, obstacles, tau_prev, margin, self._out)  # fmt: skip
        ld.placed(rot)
        if status == OVERLAP:  # python-fcl's signed distances, then the one-by-one fill
            pairs = ld.pairs_from(obstacles, self.influence, caps, obst, dist, point, normal)
            status = FILLED if all_finite(tau) else NOT_FINITE
            if status == FILLED:
                qp.fill(StepContext(dyn, tau_prev, obstacles, pairs, margin), tau,
                        self.impedance.task_metric)  # fmt: skip
        else:
            pairs = DistancePairs(caps, obst, dist, point, normal, float(smallest))
            if status == FILLED:
                qp.filled()
            elif status == TOO_MANY:  # the one-by-one fill says how many, and raises
                qp.fill(StepContext(dyn, tau_prev, obstacles, pairs, margin), tau,
                        self.impedance.task_metric)  # fmt: skip
        return Arithmetic(status, tau, pairs, float(table_min))
