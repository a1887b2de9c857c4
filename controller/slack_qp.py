"""The safety QP's solver: a dense ProxSuite QP over (ddq, s) whose soft rows share one slack s.

A QP whose rows cannot all hold has no solution, and ProxSuite does not say so quickly: its
infeasibility test needs far more iterations than a 1 kHz budget, so such a step used to end at
`max_iter` (the cause of nearly every PROXQP_MAX_ITER_REACHED in the scenario campaign: the
torque window, 1 Nm a step, cannot realise a barrier against an obstacle closing faster than the
arm can retreat). Here the rows that may give way carry a slack, so the problem always has a
solution as long as the hard rows agree:

    minimise 1/2 (ddq - ddq*)^T H (ddq - ddq*) + mu s + 1/2 rho s^2,   s >= 0
    subject to  hard rows:               l <= C ddq <= u
                soft rows:               C ddq + s >= l
                joint bounds:            l_box <= ddq <= u_box           (soft_box: -s, +s)

mu is an exact penalty: when every row can hold, s = 0 and ddq is the strict problem's solution
(mu far above the rows' multipliers); when they cannot, s is the smallest violation the hard rows
allow, tracking second. The safety QP (controller.safety_qp) uses one of these with the obstacle
and table barriers soft (joint and torque limits hard) and, should even those disagree, a second
with only the torque window hard and the joint bounds soft, to brake.
A state past a barrier lasts several steps, so a step after a solved one starts warm from its
solution (an update, not an init).
"""

from __future__ import annotations

import numpy as np

from controller.constraints import INF
from controller.kernels import all_finite
from controller.proxsuite_build import proxqp

SLACK_LINEAR = 1e5  # mu relative to the largest diagonal entry of H: an exact penalty
SLACK_QUADRATIC = 10.0  # rho relative to it: keeps the problem strictly convex in s


ALIGN = 64  # bytes: every array handed to ProxSuite starts on a cache line


def aligned_full(shape: int | tuple[int, ...], value: float) -> np.ndarray:
    """np.full(shape, value) whose data starts on an ALIGN-byte boundary, so that the arrays
    ProxSuite maps start alike in every process, wherever malloc puts them (one half of keeping
    its answers the same to the bit; controller.proxsuite_build is the other)."""
    n = int(np.prod(shape))
    raw = np.empty(n + ALIGN // 8, dtype=np.float64)
    start = (-raw.ctypes.data % ALIGN) // 8
    out = raw[start : start + n].reshape(shape)
    out.fill(value)
    return out


class SlackQP:
    """A ProxSuite dense QP over (ddq, s) for the rows of a SafetyQP (sizes fixed)."""

    def __init__(
        self,
        nv: int,
        n_rows: int,
        eps_abs: float,
        eps_primal_inf: float,
        max_iter: int,
        max_iter_in: int,
        soft_box: bool = False,
    ) -> None:
        self.nv, self.n_rows, self.soft_box = nv, n_rows, soft_box
        self.m = n_rows + (2 * nv if soft_box else 0)  # the rows, then the joint bounds as rows
        # PrimalDualLDLT: measured ~35% faster than ProxSuite's automatic choice here
        self.qp = proxqp.dense.QP(
            nv + 1, 0, self.m, True, proxqp.dense.HessianType.Dense,
            proxqp.dense.DenseBackend.PrimalDualLDLT,
        )  # fmt: skip
        s = self.qp.settings
        s.eps_abs, s.eps_rel, s.eps_primal_inf = eps_abs, 0.0, eps_primal_inf
        s.max_iter, s.max_iter_in, s.verbose = max_iter, max_iter_in, False
        s.frequence_infeasibility_check = 1
        self.H = aligned_full((nv + 1, nv + 1), 0.0)
        self.g = aligned_full(nv + 1, 0.0)
        self.C = aligned_full((self.m, nv + 1), 0.0)
        self.l = aligned_full(self.m, -INF)
        self.u = aligned_full(self.m, INF)
        self.l_box = aligned_full(nv + 1, -INF)
        self.u_box = aligned_full(nv + 1, INF)
        self.l_box[nv] = 0.0  # s >= 0
        if soft_box:
            eye = np.eye(nv)
            r = n_rows
            self.C[r : r + nv, :nv], self.C[r : r + nv, nv] = eye, 1.0  # ddq + s >= l_box
            self.C[r + nv :, :nv], self.C[r + nv :, nv] = eye, -1.0  # ddq - s <= u_box
        self._warm = False  # the last solve succeeded: start the next from it
        self.status = "not solved"
        self.iterations = 0
        self.cold_starts = 0  # solves that began cold (the first, and after a failed one)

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
        """(solved, ddq, slack): H, g, C, lo, hi, l_box, u_box are the strict problem's, `soft`
        its rows that get the slack (lower bounds only). Status and iterations are kept in
        `status` and `iterations`; the rows' multipliers in `qp.results.z`."""
        nv, r = self.nv, self.n_rows
        scale = max(float(np.max(np.diag(H))), 1e-9)
        self.H[:nv, :nv] = H
        self.H[nv, nv] = SLACK_QUADRATIC * scale
        self.g[:nv] = g
        self.g[nv] = SLACK_LINEAR * scale
        self.C[:r, :nv], self.l[:r], self.u[:r] = C, lo, hi
        self.C[:r, nv] = 0.0
        self.C[soft, nv] = 1.0
        if self.soft_box:
            self.l[r : r + nv], self.u[r : r + nv] = l_box, INF
            self.l[r + nv :], self.u[r + nv :] = -INF, u_box
        else:
            self.l_box[:nv], self.u_box[:nv] = l_box, u_box
        qp = self.qp
        ok, x = False, np.full(nv + 1, np.nan)
        if self._warm:
            qp.update(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box,
                      update_preconditioner=False)  # fmt: skip
            ok, x = self._solve()
        if not ok:  # cold: a fresh init, also the one retry of a warm start that failed (stale
            # duals after a large change of the problem can stall ProxSuite). NB: ProxSuite 0.8
            # crashes if WARM_START_WITH_PREVIOUS_RESULT is set before the first solve after init.
            self.cold_starts += 1
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box)
            ok, x = self._solve()
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._warm = ok
        info = qp.results.info
        self.status, self.iterations = info.status.name, int(info.iter)
        return ok, x[:nv], max(float(x[nv]), 0.0) if ok else np.inf

    def _solve(self) -> tuple[bool, np.ndarray]:
        self.qp.solve()
        return finite_solution(self.qp)


def finite_solution(qp: proxqp.dense.QP) -> tuple[bool, np.ndarray]:
    """(whether ProxSuite solved `qp` with a finite solution, a copy of that solution: res.x is
    a view of ProxSuite's own memory)."""
    res = qp.results
    x = np.array(res.x)
    return res.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED and all_finite(x), x
