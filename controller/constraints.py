"""Safety-QP constraints on the joint acceleration ddq, each a small object giving its rows.

Every constraint gives `rows(ctx) -> (G, lower, upper)` meaning lower <= G ddq <= upper for the
current state, in the spirit of mink's `Limit` classes. G = None means the identity: those rows
become ProxSuite's box constraints on ddq. The control step does not allocate them: a
`BoxConstraint` intersects its bounds into the QP's box (`fill(ctx, l_box, u_box)`), a
`RowConstraint` writes its rows into the QP's own arrays (`fill(ctx, C, lower, upper, r)`), each
with one compiled kernel; `rows` is the same fill into fresh arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.dynamics import RobotDynamics
from controller.kernels import (
    distance_rows_into,
    limit_barrier_into,
    table_distances,
    table_rows_into,
    torque_rows_into,
    torque_window,
    velocity_barrier_into,
)
from controller.link_distances import DistancePairs, LinkDistances
from controller.robot_config import QPConfig, RobotConfig
from geometry.spheres import Spheres

INF = 1e20  # ProxSuite's "no bound"

Rows = tuple[np.ndarray | None, np.ndarray, np.ndarray]


@dataclass
class StepContext:
    """What the constraints read at one control step."""

    dyn: RobotDynamics
    tau_prev: np.ndarray
    obstacles: Spheres
    pairs: DistancePairs
    safety_margin: float


class BoxConstraint:
    """Bounds on ddq itself: `fill` intersects them into the QP's box."""

    def fill(self, ctx: StepContext, l_box: np.ndarray, u_box: np.ndarray) -> None:
        raise NotImplementedError

    def rows(self, ctx: StepContext) -> Rows:
        nv = ctx.dyn.model.nv
        lower, upper = np.full(nv, -INF), np.full(nv, INF)
        self.fill(ctx, lower, upper)
        return None, lower, upper


class RowConstraint:
    """General rows lower <= G ddq <= upper: `fill` writes them from row r on."""

    def count(self, ctx: StepContext) -> int:
        """How many rows `fill` writes in this state."""
        raise NotImplementedError

    def fill(self, ctx: StepContext, C: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             r: int) -> int:  # fmt: skip
        """Write the rows into C[r:], lower[r:], upper[r:]; how many, or -1 (nothing written)
        if they do not fit."""
        raise NotImplementedError

    def rows(self, ctx: StepContext) -> Rows:
        m = self.count(ctx)
        G, lower, upper = np.zeros((m, ctx.dyn.model.nv)), np.zeros(m), np.zeros(m)
        self.fill(ctx, G, lower, upper, 0)
        return G, lower, upper


class TorqueLimit(RowConstraint):
    """|tau| <= tau_max and |tau - tau_prev| <= rate * dt, with tau = M ddq + C dq + g."""

    def __init__(self, cfg: RobotConfig) -> None:
        self.tau_max = np.array(cfg.torque_limit, dtype=float)
        self.step = float(cfg.torque_rate_limit * cfg.control_period)

    def bounds(self, tau_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torque window reachable this step."""
        return torque_window(self.tau_max, self.step, tau_prev)

    def count(self, ctx: StepContext) -> int:
        return ctx.dyn.model.nv

    def fill(self, ctx: StepContext, C: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             r: int) -> int:  # fmt: skip
        dyn = ctx.dyn
        return torque_rows_into(dyn.M, dyn.nle, self.tau_max, self.step, ctx.tau_prev, C, lower,
                                upper, r)  # fmt: skip


class JointPositionLimit(BoxConstraint):
    """Second-order barrier on each joint limit: h'' + k1 h' + k2 h >= 0, h = q_max - q etc.

    It lets a joint approach its (margin-shrunk) limit only as fast as it can still stop there.
    """

    def __init__(self, cfg: RobotConfig) -> None:
        m = cfg.qp.joint_limit_margin
        self.lo = np.array(cfg.position_min, dtype=float) + m
        self.hi = np.array(cfg.position_max, dtype=float) - m
        self.k1, self.k2 = float(cfg.qp.joint_limit_k1), float(cfg.qp.joint_limit_k2)

    def fill(self, ctx: StepContext, l_box: np.ndarray, u_box: np.ndarray) -> None:
        limit_barrier_into(self.lo, self.hi, ctx.dyn.q, ctx.dyn.dq, self.k1, self.k2, l_box, u_box)


class JointVelocityLimit(BoxConstraint):
    """First-order barrier ddq <= gain (dq_max - dq), ddq >= gain (-dq_max - dq), and no more
    acceleration towards a limit than the torque-rate limit can take back before it
    (controller.kernels.velocity_barrier_bounds): with that, the joint box and the torque window
    keep agreeing as a joint nears its velocity limit."""

    def __init__(self, cfg: RobotConfig) -> None:
        self.v = cfg.qp.velocity_margin * np.array(cfg.velocity_limit, dtype=float)
        self.gain = float(cfg.qp.velocity_gain)
        self.rate = float(cfg.torque_rate_limit)

    def fill(self, ctx: StepContext, l_box: np.ndarray, u_box: np.ndarray) -> None:
        velocity_barrier_into(self.v, ctx.dyn.dq, self.gain, ctx.dyn.M, self.rate, l_box, u_box)


class ObstacleDistance(RowConstraint):
    """Second-order barrier on each close link-obstacle pair (docs/design.md section 5):

    d'' + k1 d' + k2 (d - d_safe) >= 0, d' = n^T (J_p dq - v_obs),
    d'' ~ n^T (J_p ddq + dJ_p dq - a_obs), n the unit normal from the obstacle to the link.
    """

    def __init__(self, qp: QPConfig, distances: LinkDistances) -> None:
        self.k1, self.k2 = qp.barrier_k1, qp.barrier_k2
        self.distances = distances

    def count(self, ctx: StepContext) -> int:
        return len(ctx.pairs.distance)

    def fill(self, ctx: StepContext, C: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             r: int) -> int:  # fmt: skip
        pairs, obs, dyn = ctx.pairs, ctx.obstacles, ctx.dyn
        if len(pairs.distance) == 0:
            return 0
        return distance_rows_into(
            dyn.J_world, dyn.dJ_world, dyn.dq, self.distances.joint_count, pairs.capsule,
            pairs.obstacle, pairs.link_point, pairs.normal, obs.velocity, obs.acceleration,
            pairs.distance, ctx.safety_margin, self.k1, self.k2, C, lower, upper, r,
        )  # fmt: skip


class TableClearance(RowConstraint):
    """The same second-order barrier against the table top the robot stands on, a plane the
    QP's obstacle rows do not see: d = min(a_z, b_z) - r - z_table for each capsule that a joint
    can lower (link0 and link1 cannot), n = +z, the nearest point the lower end of the capsule's
    axis, the plane still. Without it an obstacle pressing on a link from above pushes it into the
    table, and the arm, pinned there, is overrun (bench/soak.py at 583 s before this). Each row
    also bounds the approach speed near v_b = braking_speed(d - margin), by a first-order barrier
    d'' >= gain (-v_b - d') (controller.kernels.table_rows_into): a link nears the table no faster
    than it can stop above the margin at `table_brake_deceleration` after `table_brake_delay`.
    Call `update` after `LinkDistances.place`.
    """

    def __init__(self, qp: QPConfig, distances: LinkDistances, height: float) -> None:
        self.k1, self.k2 = qp.barrier_k1, qp.barrier_k2
        self.influence, self.height = qp.influence_distance, height
        # the rows' (margin, braking deceleration, its delay, the braking bound's gain)
        self.params = np.array([qp.table_margin, qp.table_brake_deceleration,
                                qp.table_brake_delay, qp.velocity_gain])  # fmt: skip
        self.distances = distances
        self.capsules = np.flatnonzero(distances.joint_count >= 2)
        self.ncols = distances.joint_count[self.capsules]
        k = len(self.capsules)
        self.distance = np.full(k, np.inf)
        self.point = np.zeros((k, 3))  # the lower end of each capsule's axis, world

    @property
    def n_rows(self) -> int:
        return len(self.capsules)

    def update(self) -> float:
        """Each capsule's distance to the table for the placed configuration; the smallest."""
        ld = self.distances
        return float(
            table_distances(
                ld.a_world, ld.b_world, self.capsules, ld.radius, self.height, self.point,
                self.distance,
            )
        )  # fmt: skip

    def count(self, ctx: StepContext) -> int:
        return int(np.count_nonzero(self.distance < self.influence))

    def fill(self, ctx: StepContext, C: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             r: int) -> int:  # fmt: skip
        dyn = ctx.dyn
        return table_rows_into(
            dyn.J_world, dyn.dJ_world, dyn.dq, self.ncols, self.point, self.distance,
            self.influence, self.params, self.k1, self.k2, C, lower, upper, r,
        )  # fmt: skip
