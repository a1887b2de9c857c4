"""The safety filter: a dense, warm-started ProxSuite QP over the joint acceleration.

minimise 1/2 (ddq - ddq_imp)^T H (ddq - ddq_imp),  ddq_imp = M^-1 (tau_imp - C dq - g),
H = M + w J^T Lambda J,
subject to every constraint's rows; tau = M ddq + C dq + g is sent. With w = 0 this is the distance
to the impedance torque in the M^-1 metric (docs/design.md 5); w > 0 (`task_weight`) adds the
TCP-acceleration error in the Lambda metric, so that the filter prefers null-space corrections
(an elbow swings away from an obstacle instead of dragging the TCP off its path).

Most steps solve this strict problem, warm-started. When it fails, the obstacle and table
barriers may give way (controller.slack_qp: the least violation the hard rows allow, each kind
with a slack of its own, the table's dearest; then the closest tracking within it), and the
following steps start there until the barriers hold again. The joint position and velocity
bounds and the torque window are never softened here. Should those disagree among themselves,
a braking QP answers (damping, tau = M (-c dq) + C dq + g, as closely as the torque window
allows, the joint bounds giving way as little as it allows); should that fail too, the
controller brakes by clipping. Fixed problem size (unused rows are padded with free bounds) so
each ProxSuite object is reused with warm starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from controller.constraints import (
    INF,
    BoxConstraint,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleDistance,
    StepContext,
    TableClearance,
    TorqueLimit,
)
from controller.kernels import any_above, fill_problem, free_rows, qp_objective_into, settle_box
from controller.robot_config import QPConfig
from controller.slack_qp import QPSettings, SlackQP, WarmQP

ACTIVE_DUAL = 1e-6  # a row whose multiplier exceeds this binds (100x the configured eps_abs)
# m/s^2: a larger slack means the barriers gave way this step. An active soft row that could hold
# comes out of ProxSuite with a slack of a few 1e-6 (its tolerance after its own scaling):
# nothing a barrier acceleration of order 1-100 m/s^2 notices.
SLACK_TOLERANCE = 1e-4
RELAXED = "barriers_relaxed"  # the fallback reason of a step whose barriers gave way
# the table barrier's squared violation weighs this many times an obstacle's: a static surface
# the arm must not be pushed into to dodge a sphere
TABLE_WEIGHT = 1e4


@dataclass
class QPSolution:
    ok: bool  # every row held: the strict problem's solution
    tau: np.ndarray
    ddq: np.ndarray
    status: str  # ProxSuite's status, or RELAXED
    iterations: int
    obstacle_active: bool = False  # an obstacle-distance row binds: the QP holds the arm back
    relaxed: bool = False  # solved with the barriers giving way by `slack`
    slack: float = 0.0  # then: the barriers' largest violation, m/s^2
    braked: bool = False  # not solved: the braking QP's torque (within the torque window)


class SafetyQP:
    """The constraints' rows (box constraints on ddq and `n_rows` general rows) and the two
    ProxSuite QPs that solve them (controller.slack_qp)."""

    def __init__(self, nv: int, n_rows: int, cfg: QPConfig, constraints: Sequence[object]) -> None:
        self.nv, self.n_rows = nv, n_rows
        self.constraints = list(constraints)
        self.task_weight = cfg.task_weight
        settings = QPSettings(cfg.eps_abs, cfg.eps_primal_infeasible, cfg.max_iter,
                              cfg.max_iter_inner)  # fmt: skip
        self.strict = WarmQP(nv, n_rows, settings)
        # the constraints fill the strict QP's own arrays: nothing is copied to solve it
        s = self.strict
        self.C, self.l, self.u, self.l_box, self.u_box = s.C, s.l, s.u, s.l_box, s.u_box
        self._distance_rows = slice(0, 0)  # the obstacle-distance constraint's rows, this step
        self._torque_rows = slice(0, 0)  # the torque window's rows
        self._table_rows = slice(0, 0)  # the table barrier's rows
        kinds = [isinstance(c, (ObstacleDistance, TableClearance)) for c in self.constraints]
        if any(kinds) and not all(kinds[kinds.index(True) :]):
            raise ValueError("safety QP: the barrier constraints must come last (one soft block)")
        self._boxes = [c for c in self.constraints if isinstance(c, BoxConstraint)]
        named = ((ObstacleDistance, "distance"), (TableClearance, "table"), (TorqueLimit, "torque"))
        self._row_kinds = [
            (c, next((name for kind, name in named if isinstance(c, kind)), ""))
            for c in self.constraints if not isinstance(c, BoxConstraint)
        ]  # fmt: skip
        self.rows_used = 0  # rows [0, _rows_used) hold last step's constraints; the rest are free
        self.main = SlackQP(nv, n_rows, settings, slacks=2)
        self.brake = SlackQP(nv, n_rows, settings, soft_box=True)
        self._episode = False  # the last step's barriers gave way: start from the slack QP
        self.brake_damping = cfg.brake_damping
        self._C_brake = np.zeros((n_rows, nv))
        self._l_brake = np.full(n_rows, -INF)
        self._u_brake = np.full(n_rows, INF)
        self.fused = _controller_set(self.constraints)
        self.layout = np.zeros(3, dtype=np.int64)  # fill_problem's (distance, table, all) rows
        self._no_pairs = np.zeros(0, dtype=np.int64)
        self._no_points = np.zeros((0, 3))
        self._no_distances = np.zeros(0)
        distance, table = (None, None) if self.fused is None else self.fused[3:]
        self._joint_count = self._no_pairs if distance is None else distance.distances.joint_count
        barrier = distance if distance is not None else table
        # fill_problem's barrier gains and table arguments (ncols, points, distances,
        # influence, TableClearance.params), the same every step
        self.barrier_gains = (0.0, 0.0) if barrier is None else (barrier.k1, barrier.k2)
        self.table_fill = ((self._no_pairs, self._no_points, self._no_distances, 0.0,
                            np.zeros(4)) if table is None
                           else (table.ncols, table.point, table.distance, table.influence,
                                 table.params))  # fmt: skip

    def assemble(self, ctx: StepContext) -> None:
        """Fill C, l, u, l_box, u_box from the constraints (too many rows is an error)."""
        C, lo_rows, hi_rows, l_box, u_box = self.C, self.l, self.u, self.l_box, self.u_box
        l_box.fill(-INF)
        u_box.fill(INF)
        for con in self._boxes:
            con.fill(ctx, l_box, u_box)
        r = 0
        self._distance_rows = self._table_rows = slice(0, 0)
        for con, kind in self._row_kinds:
            m = con.fill(ctx, C, lo_rows, hi_rows, r)
            if m < 0:
                raise ValueError(f"safety QP: {r + con.count(ctx)} rows exceed the "
                                 f"{self.n_rows} allotted")  # fmt: skip
            if kind == "distance":
                self._distance_rows = slice(r, r + m)
            elif kind == "torque":
                self._torque_rows = slice(r, r + m)
            elif kind == "table":
                self._table_rows = slice(r, r + m)
            r += m
        if r < self.rows_used:  # rows filled last step but not this one: free again
            free_rows(C, lo_rows, hi_rows, r, self.rows_used)
        self.rows_used = r
        settle_box(l_box, u_box)  # a state already past a barrier: keep the one that brakes

    def fill(self, ctx: StepContext, tau_imp: np.ndarray,
             task_metric: np.ndarray | None = None) -> None:  # fmt: skip
        """The whole problem of this step (assemble, then objective) into the strict QP's
        arrays: for the controller's own constraints one compiled call (kernels.fill_problem),
        for any other list the constraints one by one."""
        if self.fused is None:
            self.assemble(ctx)
            self.objective(ctx, tau_imp, task_metric)
            return
        torque, position, velocity, distance, _ = self.fused
        dyn, pairs, obs = ctx.dyn, ctx.pairs, ctx.obstacles
        weight = 0.0 if task_metric is None else self.task_weight
        if pairs is None or distance is None or len(pairs.distance) == 0:
            caps = obst = self._no_pairs
            point = normal = self._no_points
            dist = self._no_distances
        else:
            caps, obst, point = pairs.capsule, pairs.obstacle, pairs.link_point
            normal, dist = pairs.normal, pairs.distance
        k1, k2 = self.barrier_gains
        t_cols, t_point, t_dist, t_influence, t_params = self.table_fill
        s, out = self.strict, self.layout
        ok = fill_problem(
            dyn.M, dyn.nle, dyn.q, dyn.dq, dyn.J_world, dyn.dJ_world, ctx.tau_prev, tau_imp,
            dyn.M if task_metric is None else task_metric, weight, torque.tau_max, torque.step,
            position.lo, position.hi, position.k1, position.k2, velocity.v, velocity.gain,
            velocity.rate, self._joint_count, caps, obst, point, normal, dist, obs.velocity,
            obs.acceleration, ctx.safety_margin, k1, k2, t_cols, t_point, t_dist, t_influence,
            t_params, s.H, s.g, s.C, s.l, s.u, s.l_box, s.u_box, self.rows_used, out,
        )  # fmt: skip
        if not ok:
            n = sum(c.count(ctx) for c, _ in self._row_kinds)
            raise ValueError(f"safety QP: {n} rows exceed the {self.n_rows} allotted")
        self.filled()

    def filled(self) -> None:
        """Take the rows kernels.fill_problem wrote (its layout in `layout`) as this step's."""
        out = self.layout
        m_dist, m_table, r = int(out[0]), int(out[1]), int(out[2])
        nv = self.nv
        self._torque_rows = slice(0, nv)
        self._distance_rows = slice(nv, nv + m_dist) if m_dist else slice(0, 0)
        self._table_rows = slice(nv + m_dist, r) if m_table else slice(0, 0)
        self.rows_used = r

    def objective(
        self, ctx: StepContext, tau_imp: np.ndarray, task_metric: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) of the QP, written into the strict QP's own; `task_metric` is J^T Lambda J
        (None: the plain M^-1 torque metric)."""
        M, H, g = ctx.dyn.M, self.strict.H, self.strict.g
        tau_free = tau_imp - ctx.dyn.nle
        if task_metric is None or self.task_weight == 0.0:
            H[:] = M
            np.negative(tau_free, out=g)
        else:
            qp_objective_into(M, task_metric, self.task_weight, tau_free, H, g)
        return H, g

    def solve(
        self,
        ctx: StepContext,
        tau_imp: np.ndarray,
        task_metric: np.ndarray | None = None,
        infeasible: bool = False,
        filled: bool = False,
    ) -> QPSolution:
        """Closest safe torque to `tau_imp`. `ok`: every row held; `relaxed`: the barriers gave
        way (by `slack`); neither: the hard rows disagree or ProxSuite failed, and `braked` says
        whether the braking QP answered (else the caller brakes by clipping).
        infeasible: fault injection, the last two rows made contradictory (ddq_0 >= 1 and
        ddq_0 <= -1) and hard, so that ProxSuite really meets a problem it cannot solve.
        filled: the problem is already in the strict QP's arrays (`fill`, or
        controller.step_arithmetic)."""
        if not filled:
            self.fill(ctx, tau_imp, task_metric)
        if infeasible:
            self.C[-2:] = 0.0
            self.C[-2:, 0] = 1.0
            self.l[-2:], self.u[-2:] = (1.0, -INF), (INF, -1.0)
            self.rows_used = self.n_rows  # the next assemble frees these rows again
        H, g = self.strict.H, self.strict.g
        dyn = ctx.dyn
        status, iterations = "", 0
        if not self._episode:
            ok, ddq = self._solve_strict(H, g)
            status, iterations = self.strict.status, self.strict.iterations
            if ok:
                return QPSolution(True, dyn.M @ ddq + dyn.nle, ddq, status, iterations,
                                  self._obstacle_binds(self.strict))  # fmt: skip
        main = self.main
        soft = [self._distance_rows, self._table_rows]
        if infeasible:  # the contradictory rows stay hard
            soft = [slice(g_.start, min(g_.stop, self.n_rows - 2)) for g_ in soft]
        ok, ddq, slack = main.solve(H, g, self.C, self.l, self.u, self.l_box, self.u_box, soft,
                                    (1.0, TABLE_WEIGHT))  # fmt: skip
        iterations += main.iterations
        if ok:
            strict = slack <= SLACK_TOLERANCE
            if strict and self._episode:  # the barriers hold again: the strict answer
                self._episode = False
                ok_s, ddq_s = self._solve_strict(H, g)
                iterations += self.strict.iterations
                if ok_s:
                    return QPSolution(True, dyn.M @ ddq_s + dyn.nle, ddq_s, self.strict.status,
                                      iterations, self._obstacle_binds(self.strict))  # fmt: skip
            self._episode = not strict
            return QPSolution(strict, dyn.M @ ddq + dyn.nle, ddq,
                              (status or main.status) if strict else RELAXED, iterations,
                              self._obstacle_binds(main.polish), relaxed=not strict,
                              slack=slack)  # fmt: skip
        self._episode = False
        sol = QPSolution(False, np.full(self.nv, np.nan), ddq, status or main.status, iterations)
        braked, ddq_b = self._brake(ctx)
        if braked:
            sol.braked, sol.ddq, sol.tau = True, ddq_b, dyn.M @ ddq_b + dyn.nle
        return sol

    def _solve_strict(self, H: np.ndarray, g: np.ndarray) -> tuple[bool, np.ndarray]:
        """Every row hard: (solved, ddq); the rows are already the strict QP's own."""
        qp = self.strict
        if H is not qp.H:
            qp.H[:], qp.g[:] = H, g
        return qp.solve()

    def _obstacle_binds(self, qp: WarmQP) -> bool:
        """Whether an obstacle-distance row's multiplier in `qp`'s last answer is active."""
        rows = self._distance_rows
        if rows.stop <= rows.start:
            return False
        return bool(any_above(qp.z, rows.start, rows.stop, ACTIVE_DUAL))

    def _brake(self, ctx: StepContext) -> tuple[bool, np.ndarray]:
        """Damping, ddq = -c dq, as closely as the torque window allows (hard), in the M metric,
        with the joint bounds soft: (solved, ddq)."""
        dyn = ctx.dyn
        rows = self._torque_rows
        C, lo, hi = self._C_brake, self._l_brake, self._u_brake
        C[rows], lo[rows], hi[rows] = self.C[rows], self.l[rows], self.u[rows]
        g = dyn.M @ (self.brake_damping * dyn.dq)  # -H ddq_b with H = M, ddq_b = -c dq
        ok, ddq, _ = self.brake.solve(dyn.M, g, C, lo, hi, self.l_box, self.u_box, slice(0, 0))
        return ok, ddq


Fused = tuple[TorqueLimit, JointPositionLimit, JointVelocityLimit, ObstacleDistance | None,
              TableClearance | None]  # fmt: skip


def _controller_set(constraints: Sequence[object]) -> Fused | None:
    """The controller's own constraints, if `constraints` is that list in that order (torque
    window, joint-limit and velocity barriers, then the obstacle and the table barrier, each
    optional): what kernels.fill_problem fills in one call. None for any other list."""
    kinds = [type(c) for c in constraints]
    head = [TorqueLimit, JointPositionLimit, JointVelocityLimit]
    if kinds[:3] != head:
        return None
    rest = list(constraints[3:])
    distance = rest.pop(0) if rest and type(rest[0]) is ObstacleDistance else None
    table = rest.pop(0) if rest and type(rest[0]) is TableClearance else None
    if rest:
        return None
    return (constraints[0], constraints[1], constraints[2], distance, table)  # type: ignore[return-value]
