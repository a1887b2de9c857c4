"""The safety QP's first fallback: the same problem with its barrier rows made soft.

When the safety QP (controller.safety_qp) has no solution within its budget, its barriers cannot
all hold this step: an obstacle closing faster than the 1 Nm-per-step torque window lets the arm
retreat, or a state already past a barrier. Braking alone ignores the obstacles. This problem
keeps the torque window hard (the real arm's limit) and relaxes every barrier row, the
obstacle-distance and table rows and the joint position and velocity bounds, by one common slack
s >= 0:

    minimise 1/2 (ddq - ddq_imp)^T H (ddq - ddq_imp) + 1/2 rho s^2
    subject to  torque rows:           l_t <= M ddq <= u_t          (hard)
                obstacle, table rows:  G ddq + s >= l_d
                joint bounds:          l_box - s <= ddq <= u_box + s

so the torque sent violates the barriers by as little as the torque window allows (rho large: the
largest violation first, tracking second). Any other row (e.g. the rows of the qp_infeasible
fault) stays hard; if this problem cannot be solved either, the controller brakes. A state past a
barrier lasts several steps, so a step after a solved one starts warm, from its solution (the
same sizes, an update instead of an init: measured on a held arm 4.8 mm inside its margin,
1,283 us a solve cold against 256 warm, in 3 iterations).
"""

from __future__ import annotations

import numpy as np
from proxsuite import proxqp

from controller.constraints import INF
from controller.kernels import all_finite

SLACK_WEIGHT = 1e3  # rho relative to the largest diagonal entry of H (at 1e6 ProxSuite stalls)
MAX_ITER = 200  # a rare step: more iterations than the strict QP's budget


class RelaxedQP:
    """A ProxSuite dense QP over (ddq, s) for the rows of a SafetyQP (sizes fixed)."""

    def __init__(self, nv: int, n_rows: int, eps_abs: float, eps_primal_inf: float) -> None:
        self.nv, self.n_rows = nv, n_rows
        self.m = n_rows + 2 * nv  # the strict rows, then the joint bounds as rows
        self.qp = proxqp.dense.QP(nv + 1, 0, self.m, True, proxqp.dense.HessianType.Dense)
        s = self.qp.settings
        s.eps_abs, s.eps_rel, s.eps_primal_inf = eps_abs, 0.0, eps_primal_inf
        s.max_iter, s.verbose = MAX_ITER, False
        self.H = np.zeros((nv + 1, nv + 1))
        self.g = np.zeros(nv + 1)
        self.C = np.zeros((self.m, nv + 1))
        self.l = np.full(self.m, -INF)
        self.u = np.full(self.m, INF)
        self.l_box = np.full(nv + 1, -INF)
        self.u_box = np.full(nv + 1, INF)
        self.l_box[nv] = 0.0  # s >= 0
        self._warm = False  # the last solve succeeded: start the next from it

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        C: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        l_box: np.ndarray,
        u_box: np.ndarray,
        soft: slice,
    ) -> tuple[bool, np.ndarray, float]:
        """(solved, ddq, slack) of the relaxed problem; H, g, C, lo, hi, l_box, u_box are the
        strict QP's, `soft` its rows that get the slack (the obstacle-distance and table rows, lower
        bounds only)."""
        nv, r = self.nv, self.n_rows
        self.H[:nv, :nv] = H
        self.H[nv, nv] = SLACK_WEIGHT * max(float(np.max(np.diag(H))), 1e-9)
        self.g[:nv] = g
        self.C[:r, :nv], self.l[:r], self.u[:r] = C, lo, hi
        self.C[:r, nv] = 0.0
        self.C[soft, nv] = 1.0
        eye = np.eye(nv)
        # l_box - s <= ddq:  ddq + s >= l_box;  ddq <= u_box + s:  ddq - s <= u_box
        self.C[r : r + nv, :nv], self.C[r : r + nv, nv] = eye, 1.0
        self.l[r : r + nv], self.u[r : r + nv] = l_box, INF
        self.C[r + nv :, :nv], self.C[r + nv :, nv] = eye, -1.0
        self.l[r + nv :], self.u[r + nv :] = -INF, u_box
        qp = self.qp
        ok, x = False, np.full(nv + 1, np.nan)
        if self._warm:
            qp.update(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box,
                      update_preconditioner=False)  # fmt: skip
            ok, x = self._solve()
        if not ok:  # cold, and the one retry of a warm start that failed (controller.safety_qp)
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box)
            ok, x = self._solve()
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._warm = ok
        return ok, x[:nv], float(x[nv]) if ok else np.inf

    def _solve(self) -> tuple[bool, np.ndarray]:
        self.qp.solve()
        return finite_solution(self.qp)


def finite_solution(qp: proxqp.dense.QP) -> tuple[bool, np.ndarray]:
    """(whether ProxSuite solved `qp` with a finite solution, a copy of that solution: res.x is
    a view of ProxSuite's own memory)."""
    res = qp.results
    x = np.array(res.x)
    return res.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED and all_finite(x), x
