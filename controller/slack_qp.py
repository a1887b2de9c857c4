"""The safety QP's solvers: a warm-started ProxSuite dense QP, and a least-violation QP for the
steps whose soft rows cannot all hold.

A QP whose rows cannot all hold has no solution, and ProxSuite does not say so quickly: its
infeasibility test needs far more iterations than a 1 kHz budget (such a step ends at
`max_iter`). Nor does an exact penalty help: with minimise f(ddq) + mu s the soft rows'
multipliers are mu itself (1e7-1e9 at the scale of M) whenever they give way, and ProxSuite's
augmented Lagrangian raises multipliers by small steps, so those steps end at `max_iter` too.
A step whose strict problem fails is therefore solved lexicographically, in two small QPs whose
multipliers stay of the order of their data:

1. least violation, over (ddq, s_1..s_k), one slack per group of soft rows,

       minimise 1/2 sum_j w_j s_j^2,  s >= 0
       subject to  hard rows:      l <= C ddq <= u,     l_box <= ddq <= u_box
                   soft group j:   C_j ddq + s_j >= l_j

   (ddq only through the rows: the objective is positive semidefinite, and ProxSuite's proximal
   iterations settle on the minimiser nearest their start), so s is the smallest violation the
   hard rows allow, exactly zero where the strict problem is feasible, the dearest group
   (largest w) giving way last. A tracking term here, however small, would make s positive
   whenever a barrier binds, and H's conditioning would leave ProxSuite short of tolerance;
2. polish: the strict problem with group j's lower bounds moved down by s_j (feasible: step 1's
   answer satisfies it), the closest tracking within the least violation.

With `soft_box` the joint bounds are the one soft group (as rows, +-s on both sides) and only
the other rows are hard: the braking QP. A step after a solved one starts warm from its solution
(an update, not an init), each ProxSuite object from its own last answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from controller.constraints import INF
from controller.kernels import all_finite
from controller.proxsuite_build import proxqp

DUALITY_GAP_REL = 1e-9  # of the least-violation objective
# the least-violation step's answer need only hold the rows: an iterate this close to feasible
# at max_iter is taken (its slack an upper bound on the least violation)
FEASIBLE = 1e-7
POLISH_GAP = 1e-6  # m/s^2 below step 1's violation: room for that iterate's residual
FALLBACK_ITERATIONS = 5  # the fallback QPs' iteration budget, times the strict QP's

MAX_ITER = proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED
SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
STATUS_NAMES = {v: v.name for v in proxqp.QPSolverOutput.__members__.values()}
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


@dataclass(frozen=True)
class QPSettings:
    """ProxSuite's settings for every QP of the safety filter (controller.robot_config.QPConfig)."""

    eps_abs: float
    eps_primal_inf: float
    max_iter: int
    max_iter_in: int


class WarmQP:
    """One ProxSuite dense QP of fixed size (n variables, m rows, box constraints) and its
    problem arrays, warm-started from its last solution."""

    def __init__(self, n: int, m: int, settings: QPSettings, duality_gap: bool = False,
                 feasible_is_enough: bool = False) -> None:  # fmt: skip
        """duality_gap: also require ProxSuite's duality gap within tolerance (a problem whose
        objective never changes: its last answer, still feasible after the rows moved, would
        otherwise pass the residual test unchanged, stale multipliers and all).
        feasible_is_enough: an answer at max_iter whose rows hold within FEASIBLE is taken."""
        self.n, self.m = n, m
        self.feasible_is_enough = feasible_is_enough
        # PrimalDualLDLT: measured ~35% faster than ProxSuite's automatic choice here
        self.qp = proxqp.dense.QP(
            n, 0, m, True, proxqp.dense.HessianType.Dense,
            proxqp.dense.DenseBackend.PrimalDualLDLT,
        )  # fmt: skip
        s = self.qp.settings
        s.eps_abs, s.eps_rel, s.eps_primal_inf = settings.eps_abs, 0.0, settings.eps_primal_inf
        s.max_iter, s.max_iter_in, s.verbose = settings.max_iter, settings.max_iter_in, False
        s.frequence_infeasibility_check = 1
        if duality_gap:
            s.check_duality_gap = True
            s.eps_duality_gap_abs, s.eps_duality_gap_rel = settings.eps_abs, DUALITY_GAP_REL
        self.H = aligned_full((n, n), 0.0)
        self.g = aligned_full(n, 0.0)
        self.C = aligned_full((m, n), 0.0)
        self.l = aligned_full(m, -INF)
        self.u = aligned_full(m, INF)
        self.l_box = aligned_full(n, -INF)
        self.u_box = aligned_full(n, INF)
        self._warm = False  # the last solve succeeded: the next one starts from it
        self._nan = np.full(n, np.nan)
        self.x = self.z = self._info = None  # set by the first (cold) solve: _hold_results
        self.cold_starts = 0
        self.status, self.iterations = "", 0

    def _hold_results(self) -> None:
        """Views of ProxSuite's answer (x, z) and its info, which its solves fill in place:
        read after each solve without the bindings' accessors (taken again after an init)."""
        res = self.qp.results
        self.x, self.z, self._info = res.x, res.z, res.info

    def _answer(self) -> tuple[bool, np.ndarray]:
        """(whether ProxSuite solved the problem with a finite answer, a copy of the answer)."""
        x = self.x.copy()
        return self._info.status == SOLVED and all_finite(x), x

    def solve(self) -> tuple[bool, np.ndarray]:
        """Solve the problem held in H, g, C, l, u, l_box, u_box: (solved with a finite
        answer, a copy of the answer). A warm start that fails is retried cold once."""
        qp = self.qp
        ok, x = False, self._nan
        iterations = 0
        if self._warm:
            qp.update(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box,
                      update_preconditioner=False)  # fmt: skip
            qp.solve()
            ok, x = self._answer()
            iterations = self._info.iter
        if not ok:  # cold: a fresh init, also the one retry of a warm start that failed (stale
            # duals after a large change of the problem can stall ProxSuite). NB: ProxSuite 0.8
            # crashes if WARM_START_WITH_PREVIOUS_RESULT is set before the first solve after init.
            self.cold_starts += 1
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(self.H, self.g, None, None, self.C, self.l, self.u, self.l_box, self.u_box)
            qp.solve()
            self._hold_results()
            ok, x = self._answer()
            iterations += int(self._info.iter)
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        info = self._info
        if (not ok and self.feasible_is_enough and info.status == MAX_ITER
                and info.pri_res <= FEASIBLE and all_finite(x)):  # fmt: skip
            ok = True
        self._warm = ok
        self.status, self.iterations = STATUS_NAMES[info.status], int(iterations)
        return ok, x


class SlackQP:
    """The least-violation QP (step 1) and its polish (step 2) for the rows of a SafetyQP."""

    def __init__(
        self,
        nv: int,
        n_rows: int,
        settings: QPSettings,
        soft_box: bool = False,
        slacks: int = 1,
    ) -> None:
        """slacks: how many groups of soft rows, each with a slack of its own (soft_box: the
        joint bounds are the one group)."""
        self.nv, self.n_rows, self.soft_box = nv, n_rows, soft_box
        self.k = 1 if soft_box else slacks
        m = n_rows + (2 * nv if soft_box else 0)  # the rows, then the joint bounds as rows
        more = replace(settings, max_iter=FALLBACK_ITERATIONS * settings.max_iter)
        self.violation = WarmQP(nv + self.k, m, more, duality_gap=True, feasible_is_enough=True)
        self.polish = WarmQP(nv, m, more)
        self.violation.l_box[nv:] = 0.0  # s >= 0
        if soft_box:
            eye = np.eye(nv)
            for qp in (self.violation, self.polish):
                qp.C[n_rows : n_rows + nv, :nv] = eye
                qp.C[n_rows + nv :, :nv] = eye
            self.violation.C[n_rows:, nv] = np.r_[np.ones(nv), -np.ones(nv)]
        self.status, self.iterations = "", 0
        self.slacks = np.zeros(self.k)  # step 1's slack of each group, last solve

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        C: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        l_box: np.ndarray,
        u_box: np.ndarray,
        soft: slice | Sequence[slice],
        weights: Sequence[float] = (1.0,),
    ) -> tuple[bool, np.ndarray, float]:
        """(solved, ddq, slack): H, g, C, lo, hi, l_box, u_box are the strict problem's (tracking
        1/2 ddq^T H ddq + g^T ddq), `soft` its rows that may give way (lower bounds only), one
        slice per group, group j's violation weighted by weights[j] (the largest slack is
        returned; soft_box: the joint bounds, `soft` unused)."""
        nv, r, k = self.nv, self.n_rows, self.k
        groups = () if self.soft_box else (soft,) if isinstance(soft, slice) else tuple(soft)
        v, p = self.violation, self.polish
        for j in range(k):
            v.H[nv + j, nv + j] = weights[j] if j < len(weights) else 1.0
        v.C[:r, :nv], v.l[:r], v.u[:r] = C, lo, hi
        v.C[:r, nv:] = 0.0
        for j, rows in enumerate(groups[:k]):
            v.C[rows, nv + j] = 1.0
        if self.soft_box:
            v.l[r : r + nv], v.u[r : r + nv] = l_box, INF
            v.l[r + nv :], v.u[r + nv :] = -INF, u_box
        else:
            v.l_box[:nv], v.u_box[:nv] = l_box, u_box
        ok, x = v.solve()
        self.status, self.iterations = v.status, v.iterations
        if not ok:
            return False, x[:nv], np.inf
        s = np.maximum(x[nv:], 0.0)
        self.slacks[:] = s
        # step 2: the strict problem with each group's bounds lowered by its violation
        p.H[:], p.g[:], p.C[:r], p.u[:r] = H, g, C, hi
        p.l[:r] = lo
        if self.soft_box:
            p.l[r : r + nv], p.u[r : r + nv] = l_box - s[0] - POLISH_GAP, INF
            p.l[r + nv :], p.u[r + nv :] = -INF, u_box + s[0] + POLISH_GAP
        else:
            p.l_box[:], p.u_box[:] = l_box, u_box
            for j, rows in enumerate(groups[:k]):
                p.l[rows] -= s[j] + POLISH_GAP
        ok2, y = p.solve()
        self.iterations += p.iterations
        ddq = y if ok2 else x[:nv]  # step 1's answer satisfies the same rows
        return True, ddq, float(np.max(s)) if k else 0.0
