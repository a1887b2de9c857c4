"""The safety filter: a dense, warm-started ProxSuite QP over the joint acceleration.

minimise 1/2 (ddq - ddq_imp)^T H (ddq - ddq_imp),  ddq_imp = M^-1 (tau_imp - C dq - g),
H = M + w J^T Lambda J,
subject to every constraint's rows; tau = M ddq + C dq + g is sent. With w = 0 this is the distance
to the impedance torque in the M^-1 metric (DESIGN.md section 5); w > 0 (`task_weight`) adds the
TCP-acceleration error in the Lambda metric, so that the filter prefers null-space corrections
(an elbow swings away from an obstacle instead of dragging the TCP off its path).
Fixed problem size (unused rows are padded with free bounds) so one ProxSuite object is reused
with warm starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from proxsuite import proxqp

from controller.constraints import INF, ObstacleDistance, StepContext, TableClearance
from controller.kernels import qp_objective
from controller.relaxed_qp import RelaxedQP, finite_solution
from controller.robot_config import QPConfig

ACTIVE_DUAL = 1e-6  # a row whose multiplier exceeds this binds (100x the configured eps_abs)


@dataclass
class QPSolution:
    ok: bool
    tau: np.ndarray
    ddq: np.ndarray
    status: str
    iterations: int
    obstacle_active: bool = False  # an obstacle-distance row binds: the QP holds the arm back
    relaxed: bool = False  # not solved, but the relaxed problem was (controller.relaxed_qp)
    slack: float = 0.0  # then: the barriers' largest violation, m/s^2 or rad/s^2


class SafetyQP:
    """Holds one ProxSuite dense QP with box constraints on ddq and `n_rows` general rows."""

    def __init__(self, nv: int, n_rows: int, cfg: QPConfig, constraints: Sequence[object]) -> None:
        self.nv, self.n_rows = nv, n_rows
        self.constraints = list(constraints)
        self.task_weight = cfg.task_weight
        # PrimalDualLDLT: measured ~35% faster than the automatic choice (PrimalLDLT) here
        self.qp = proxqp.dense.QP(
            nv, 0, n_rows, True, proxqp.dense.HessianType.Dense,
            proxqp.dense.DenseBackend.PrimalDualLDLT,
        )  # fmt: skip
        s = self.qp.settings
        s.eps_abs = cfg.eps_abs
        s.eps_rel = 0.0
        s.eps_primal_inf = cfg.eps_primal_infeasible
        s.max_iter = cfg.max_iter
        s.max_iter_in = cfg.max_iter_inner
        s.frequence_infeasibility_check = 1
        s.verbose = False
        self._initialised = False
        self.C = np.zeros((n_rows, nv))
        self.l = np.full(n_rows, -INF)
        self.u = np.full(n_rows, INF)
        self.l_box = np.full(nv, -INF)
        self.u_box = np.full(nv, INF)
        self._distance_rows = slice(0, 0)  # the obstacle-distance constraint's rows, this step
        self._barrier_rows = slice(0, 0)  # those and the table's: the relaxed QP's soft rows
        kinds = [isinstance(c, (ObstacleDistance, TableClearance)) for c in self.constraints]
        if any(kinds) and not all(kinds[kinds.index(True) :]):
            raise ValueError("safety QP: the barrier constraints must come last (one soft block)")
        self._kinds = [
            (c, isinstance(c, ObstacleDistance), k)
            for c, k in zip(self.constraints, kinds, strict=True)
        ]
        self._rows_used = 0  # rows [0, _rows_used) hold last step's constraints; the rest are free
        self.relaxed = RelaxedQP(nv, n_rows, cfg.eps_abs, cfg.eps_primal_infeasible)

    def assemble(self, ctx: StepContext) -> None:
        """Fill C, l, u, l_box, u_box from the constraints (too many rows is an error)."""
        C, lo_rows, hi_rows, l_box, u_box = self.C, self.l, self.u, self.l_box, self.u_box
        r = 0
        soft_start = None
        boxed = False
        for con, is_distance, is_barrier in self._kinds:
            G, lo, hi = con.rows(ctx)
            if G is None:
                if boxed:
                    np.maximum(l_box, lo, out=l_box)
                    np.minimum(u_box, hi, out=u_box)
                else:
                    l_box[:], u_box[:] = lo, hi
                    boxed = True
                continue
            m = len(lo)
            if r + m > self.n_rows:
                raise ValueError(f"safety QP: {r + m} rows exceed the {self.n_rows} allotted")
            C[r : r + m] = G
            lo_rows[r : r + m] = lo
            hi_rows[r : r + m] = hi
            if is_distance:
                self._distance_rows = slice(r, r + m)
            if is_barrier and soft_start is None:
                soft_start = r
            r += m
        if r < self._rows_used:  # rows filled last step but not this one: free again
            C[r : self._rows_used] = 0.0
            lo_rows[r : self._rows_used] = -INF
            hi_rows[r : self._rows_used] = INF
        self._rows_used = r
        if not boxed:
            l_box[:], u_box[:] = -INF, INF
        self._barrier_rows = slice(r if soft_start is None else soft_start, r)
        # conflicting box bounds (a state already past a barrier): keep the one that brakes
        bad = l_box > u_box
        if bad.any():
            mid = 0.5 * (l_box[bad] + u_box[bad])
            l_box[bad] = mid
            u_box[bad] = mid

    def objective(
        self, ctx: StepContext, tau_imp: np.ndarray, task_metric: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(H, g) of the QP; `task_metric` is J^T Lambda J (None: the plain M^-1 torque metric)."""
        M = ctx.dyn.M
        tau_free = tau_imp - ctx.dyn.nle
        if task_metric is None or self.task_weight == 0.0:
            return M, -tau_free
        return qp_objective(M, task_metric, self.task_weight, tau_free)

    def solve(
        self,
        ctx: StepContext,
        tau_imp: np.ndarray,
        task_metric: np.ndarray | None = None,
        infeasible: bool = False,
    ) -> QPSolution:
        """Closest safe torque to `tau_imp`; `ok` is False if ProxSuite did not solve it.
        Then the problem with its barriers made soft is solved (controller.relaxed_qp):
        `relaxed` and its torque if it was, else the failed iterate (never to be sent).
        infeasible: fault injection, the last two rows made contradictory (ddq_0 >= 1 and
        ddq_0 <= -1), so that ProxSuite really meets a problem it cannot solve."""
        self.assemble(ctx)
        if infeasible:
            self.C[-2:] = 0.0
            self.C[-2:, 0] = 1.0
            self.l[-2:], self.u[-2:] = (1.0, -INF), (INF, -1.0)
            self._rows_used = self.n_rows  # the next assemble frees these rows again
        H, g = self.objective(ctx, tau_imp, task_metric)
        qp = self.qp
        warm = self._initialised
        ok = False
        if warm:
            qp.update(
                H,
                g,
                None,
                None,
                self.C,
                self.l,
                self.u,
                self.l_box,
                self.u_box,
                update_preconditioner=False,  # kept from the last init: saves ~40% of the time
            )
            qp.solve()
            ok, ddq = finite_solution(qp)
        if not ok:
            # cold start: a fresh init, also the one retry when a warm start failed (after a large
            # change of the problem, e.g. distance rows leaving, stale duals can stall ProxSuite
            # or make it misreport infeasibility). NB: ProxSuite 0.8
            # crashes if WARM_START_WITH_PREVIOUS_RESULT is set before the first solve after init.
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(H, g, None, None, self.C, self.l, self.u, self.l_box, self.u_box)
            qp.solve()
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            ok, ddq = finite_solution(qp)
        res = qp.results
        dyn = ctx.dyn
        tau = dyn.M @ ddq + dyn.nle
        self._initialised = ok  # a failed iterate is a poor warm start
        rows = self._distance_rows
        active = ok and rows.stop > rows.start and bool(np.any(np.abs(res.z[rows]) > ACTIVE_DUAL))
        info = res.info
        sol = QPSolution(ok, tau, ddq, info.status.name, int(info.iter), active)
        if not ok:
            sol.relaxed, ddq, sol.slack = self.relaxed.solve(
                H, g, self.C, self.l, self.u, self.l_box, self.u_box, self._barrier_rows
            )
            if sol.relaxed:
                sol.ddq, sol.tau = ddq, dyn.M @ ddq + dyn.nle
        return sol
