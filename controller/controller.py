"""One control step, state in, torque out: timing -> impedance -> distances -> safety QP.

Never waits for anything and never returns a non-finite or out-of-range torque. The safety QP
(controller.safety_qp) lets the obstacle and table barriers give way when they cannot hold (the
joint and torque limits hard); where the joint limits and the torque window disagree, or a result
is non-finite, it brakes (damping within the torque window); each such step counted, with its
reason.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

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
from controller.kernels import all_finite, warm_up
from controller.link_distances import LinkDistances
from controller.path_timing import CartesianCommand, PathTiming
from controller.pose_path import PosePath
from controller.robot_config import RobotConfig
from controller.robot_model import RobotModel
from controller.safety_qp import SafetyQP
from controller.spline_kernels import warm_up as warm_up_splines
from controller.step_arithmetic import FILLED, StepArithmetic
from geometry.spheres import Spheres

# where a step's time goes: Pinocchio, the timing (Ruckig and the path), the compiled arithmetic
# (impedance law, capsule-sphere pairs, the QP's rows: controller.step_arithmetic) with
# python-fcl on overlapping pairs, and the safety QP's solve and fallbacks
PARTS = ("pinocchio", "ruckig", "arithmetic", "qp")


def clip_to(tau: np.ndarray, window: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """tau clipped into the torque window (lower <= upper): np.clip's result, at 1.4 us on 7
    numbers against np.clip's 4.7."""
    return np.minimum(np.maximum(tau, window[0]), window[1])


@dataclass
class StepInfo:
    """What one step did, for logging (arrays are copies owned by the caller)."""

    tau: np.ndarray
    command_position: np.ndarray
    command_quat: np.ndarray
    tcp_position: np.ndarray
    tcp_rotation: np.ndarray
    min_clearance: float
    n_pairs: int
    fallback: bool
    path_done: bool
    part_us: dict[str, float] = field(default_factory=dict)
    obstacle_active: bool = False  # the QP's obstacle-distance constraint held the arm back
    relaxed: bool = False  # a fallback step whose barriers gave way (else it braked)
    table_clearance: float = np.inf  # m: the capsules' smallest distance to the table top


@dataclass
class ControllerCounters:
    steps: int = 0
    qp_fallbacks: int = 0
    # why each fallback: ProxSuite's status (e.g. PROXQP_MAX_ITER_REACHED) or "non-finite"
    fallback_reasons: dict[str, int] = field(default_factory=dict)
    relaxed: int = 0  # of the fallbacks: the barriers gave way, the joint limits held
    braked_by_clipping: int = 0  # of the others: the braking QP failed too, damping clipped
    numerical_faults: int = 0
    timing_errors: int = 0


class CartesianController:
    """Tracks a `PosePath` with the impedance law, filtered by the safety QP."""

    def __init__(
        self,
        cfg: RobotConfig,
        panda: RobotModel,
        safety_margin: float,
        distance_constraints: bool = True,
    ) -> None:
        self.cfg = cfg
        warm_up()  # compiled kernels load now, not during the first control step
        warm_up_splines()
        self.dyn = RobotDynamics(panda)
        self.timing = PathTiming(cfg.timing, cfg.control_period)
        self.impedance = ImpedanceLaw(cfg.impedance)
        self.distances = LinkDistances(panda, cfg.capsules)
        self.safety_margin = safety_margin
        self.torque_limit = TorqueLimit(cfg)
        constraints: list[object] = [
            self.torque_limit,
            JointPositionLimit(cfg),
            JointVelocityLimit(cfg),
        ]
        if distance_constraints:
            constraints.append(ObstacleDistance(cfg.qp, self.distances))
        self.table: TableClearance | None = None
        if cfg.qp.table_height is not None:
            self.table = TableClearance(cfg.qp, self.distances, cfg.qp.table_height)
            constraints.append(self.table)
        rows = 7 + cfg.qp.max_distance_rows + (0 if self.table is None else self.table.n_rows)
        self.qp = SafetyQP(panda.model.nv, rows, cfg.qp, constraints)
        self.arithmetic = StepArithmetic(self.impedance, self.distances, self.qp, cfg.qp)
        self.arithmetic.warm_up(self.dyn)
        self.barrier_margin = safety_margin + cfg.qp.barrier_buffer
        self.tau_prev: np.ndarray | None = None
        self.counters = ControllerCounters()
        self.force_infeasible = False  # fault injection: the QP given contradictory rows

    def set_path(self, path: PosePath, near: float | None = None) -> None:
        """Follow a new path; the timing continues from the current command without a jump
        (`near`: a guess of the command's arc length on the new path)."""
        self.timing.set_path(path, near)

    def brake_torque(self, window: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Damp the joints to a stop: tau = M (-c dq) + C dq + g, clipped to the torque window."""
        dyn = self.dyn
        tau = dyn.M @ (-self.cfg.qp.brake_damping * dyn.dq) + dyn.nle
        return clip_to(tau, window)

    def step(self, q: np.ndarray, dq: np.ndarray, obstacles: Spheres) -> StepInfo:
        """Compute the torque to hold until the next step."""
        c = self.counters
        c.steps += 1
        t0 = time.perf_counter()
        if not (all_finite(q) and all_finite(dq)):
            c.numerical_faults += 1
            tau = np.zeros(7) if self.tau_prev is None else self.tau_prev.copy()
            return self._info(tau, None, np.inf, 0, True, {})
        dyn = self.dyn
        dyn.update(q, dq)
        if self.tau_prev is None:
            self.tau_prev = dyn.nle.copy()  # start from gravity compensation, not from zero
        t1 = time.perf_counter()
        cmd = self.timing.step()
        t2 = time.perf_counter()
        tau_prev = self.tau_prev
        ar = self.arithmetic.run(dyn, cmd, obstacles, tau_prev, self.barrier_margin)
        e = self.impedance.error
        self.timing.follow_lag(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
        tau_imp, pairs = ar.tau_imp, ar.pairs
        t3 = time.perf_counter()
        window = self.torque_limit.bounds(tau_prev)
        fallback = active = relaxed = False
        reason = "non-finite"
        sol = None
        if ar.status == FILLED:
            ctx = StepContext(dyn, tau_prev, obstacles, pairs, self.barrier_margin)
            sol = self.qp.solve(ctx, tau_imp, self.impedance.task_metric, self.force_infeasible,
                                filled=True)  # fmt: skip
            tau, active = sol.tau, sol.obstacle_active
            if not sol.ok:
                fallback, relaxed, reason = True, sol.relaxed, sol.status
        else:
            c.numerical_faults += 1
            fallback = True
        if fallback or not all_finite(tau):
            c.qp_fallbacks += 1
            c.fallback_reasons[reason] = c.fallback_reasons.get(reason, 0) + 1
            fallback = True
            relaxed = relaxed and all_finite(tau)
            if relaxed:  # the barriers as nearly kept as the hard limits allow
                c.relaxed += 1
            elif not (sol is not None and sol.braked and all_finite(tau)):
                c.braked_by_clipping += 1
                tau = self.brake_torque(window)
        tau = clip_to(tau, window)
        self.tau_prev = tau
        t4 = time.perf_counter()
        parts = {
            "pinocchio": (t1 - t0) * 1e6,
            "ruckig": (t2 - t1) * 1e6,
            "arithmetic": (t3 - t2) * 1e6,
            "qp": (t4 - t3) * 1e6,
        }
        info = self._info(tau.copy(), cmd, pairs.min_distance, len(pairs.distance), fallback, parts)
        info.obstacle_active, info.relaxed = active, relaxed
        info.table_clearance = ar.table_clearance
        return info

    def _info(
        self,
        tau: np.ndarray,
        cmd: CartesianCommand | None,
        clearance: float,
        n_pairs: int,
        fallback: bool,
        parts: dict[str, float],
    ) -> StepInfo:
        dyn = self.dyn
        return StepInfo(
            tau=tau,
            command_position=np.full(3, np.nan) if cmd is None else np.array(cmd.position),
            command_quat=np.full(4, np.nan) if cmd is None else np.array(cmd.quat),
            tcp_position=dyn.tcp_position.copy(),
            tcp_rotation=dyn.tcp_rotation.copy(),
            min_clearance=float(clearance),
            n_pairs=n_pairs,
            fallback=fallback,
            path_done=bool(cmd is not None and cmd.done),
            part_us=parts,
        )
