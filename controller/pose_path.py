"""Immutable TCP pose path on a scaled arc length, for the Ruckig path timing.

The parameter s has ds^2 = |dp|^2 + (rho dtheta)^2 with rho = v_max / omega_max, so |ds/dt| <= v_max
keeps both Cartesian speed limits. The path is a chain of smooth pieces joined at stop points
(sharp corners, where the timing comes to rest). Each piece is one C2 cubic spline over s of the
7 numbers (position, quaternion components); quaternions are normalised after evaluation.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controller.kernels import all_finite
from controller.quaternion import (
    ZERO_NORM,
    quat_conjugate,
    quat_make_continuous,
    quat_multiply,
    quat_slerp,
    quat_to_rotvec,
)
from controller.robot_config import TimingLimits
from controller.spline_kernels import (
    cubic_spline_coefficients,
    first_nonfinite_row,
    lookahead_min,
    pose_state,
    refine_projection,
    speed_caps,
    spline_arc_length,
    spline_grid,
    spline_poses,
    step_parts,
    strictly_increasing,
    unit_rows,
)

Array = NDArray[np.float64]
Pose = tuple[Array, Array, Array, Array, Array, Array]

UNIT_TOLERANCE = 1e-3  # |norm - 1| above this is an error, below it the row is normalised
_MIN_STEP = 1e-9  # scaled length under which consecutive poses count as duplicates
_GRID_PER_INTERVAL = 4  # cap/projection grid points per spline interval
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_NEAR_D2 = 1e-6  # (1 mm)^2: a projection from a guess this close to the path is accepted


# ----------------------------------------------------------------------------- validation
def _validate_positions(p: ArrayLike, name: str) -> Array:
    p = np.array(p, dtype=float, order="C")  # C order: the kernels are compiled for it
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {p.shape}")
    bad = first_nonfinite_row(p)
    if bad >= 0:
        raise ValueError(f"{name} row {bad} is not finite")
    return p


def _validate_quats(q: ArrayLike, name: str) -> Array:
    q = np.array(q, dtype=float, order="C")
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"{name} must have shape (N, 4), got {q.shape}")
    bad = first_nonfinite_row(q)
    if bad >= 0:
        raise ValueError(f"{name} row {bad} is not finite")
    unit, bad, norm = unit_rows(q, UNIT_TOLERANCE)
    if bad >= 0:
        raise ValueError(
            f"{name} row {bad} has norm {norm:.6g}: not a unit quaternion (w, x, y, z)"
        )
    return unit


def _scaled_steps(p: Array, q: Array, rho: float) -> Array:
    """Scaled chord lengths sqrt(|dp|^2 + (rho dtheta)^2) between consecutive poses (q
    sign-continuous; dtheta as quat_angle's, bit for bit, NaN for a zero quaternion)."""
    dp, vec, w = step_parts(p, q, ZERO_NORM)
    dth = np.where(vec >= 0.0, 2.0 * np.arctan2(vec, w), np.nan)
    return np.sqrt(dp**2 + (rho * dth) ** 2)


def _drop_duplicates(p: Array, q: Array, rho: float) -> tuple[Array, Array, Array]:
    """The poses without those that repeat the one before, and the scaled steps between them."""
    steps = _scaled_steps(p, q, rho)
    moved = steps > _MIN_STEP
    if np.all(moved):
        return p, q, steps
    keep = np.concatenate([[True], moved])
    p, q = p[keep], q[keep]
    if len(p) < 2:
        raise ValueError("the path has zero length (all poses coincide)")
    return p, q, _scaled_steps(p, q, rho)


_FREE_START = np.zeros(7)


def _fit(s: Array, X: Array, start_tangent: ArrayLike | None) -> tuple[Array, Array]:
    """(s, coefficients (4, n - 1, 7), highest power first) of the C2 cubic spline through X
    (n, 7) over s: not-a-knot at both ends, or dX/ds clamped to `start_tangent` at the start.
    scipy's CubicSpline(s, X, axis=0, bc_type=...), the same coefficients to the last bit for
    n >= 4 (tests/controller/test_spline_kernels.py), compiled: 15 us against 0.7-0.8 ms a
    re-planned path's spline, where scipy's time is its input handling."""
    if len(s) < 2 or X.shape != (len(s), 7):
        raise ValueError(f"a spline piece needs s (n,) and X (n, 7), n >= 2; got {X.shape}")
    if not strictly_increasing(s):
        raise ValueError("s must be strictly increasing")
    if start_tangent is None:
        return s, cubic_spline_coefficients(s, X, _FREE_START, False)
    d = np.asarray(start_tangent, dtype=float)
    if d.shape != (7,) or not all_finite(d):
        raise ValueError(f"start_tangent must be 7 finite numbers, got shape {d.shape}")
    return s, cubic_spline_coefficients(s, X, d, True)


# ----------------------------------------------------------------------------- timing
def _braking_distance(v: float, a0: float, a_max: float, jerk: float) -> float:
    """Upper bound of the distance to stop from speed v, acceleration a0 >= 0 (jerk-limited)."""
    t1 = a0 / jerk  # bring the acceleration down to zero
    v_peak = v + a0 * a0 / (2.0 * jerk)
    d1 = v_peak * t1
    if v_peak >= a_max * a_max / jerk:
        d2 = 0.5 * v_peak * (v_peak / a_max + a_max / jerk)
    else:
        d2 = v_peak * math.sqrt(v_peak / jerk)
    return d1 + d2


class PosePath:
    """A TCP pose path: chain of C2 spline pieces over scaled arc length, with a speed cap."""

    __slots__ = (
        "_brk",
        "_brk_array",
        "_coef",
        "_grid_cap",
        "_grid_piece",
        "_grid_pos",
        "_grid_quat",
        "_grid_s",
        "_grid_s_view",
        "_lim",
        "_lookahead",
        "_piece_grid",
        "_piece_iv",
        "_rho",
        "_splines",
        "_starts",
        "_stops",
        "_tangential_acc",
        "_win_cap",
    )

    def __init__(
        self,
        pieces: Sequence[tuple[ArrayLike, ArrayLike]],
        limits: TimingLimits,
        normal_share: float = 0.5,
        start_tangent: ArrayLike | None = None,
    ) -> None:
        """Build from pieces (s (n,) increasing, X (n, 7) = [p, q] sign-continuous), contiguous.

        Prefer `from_waypoints` / `from_samples`, which validate their inputs. `normal_share` is the
        part of each acceleration budget reserved for the curvature (normal) term.
        `start_tangent`: dX/ds (7,) at the first piece's start (a clamped end; else not-a-knot).
        """
        if not 0.0 < normal_share < 1.0:
            raise ValueError("normal_share must be in (0, 1)")
        self._lim = limits
        self._rho = limits.max_linear_velocity / limits.max_angular_velocity
        self._splines: list[tuple[Array, Array]] = []  # (knots, coefficients) per piece
        starts, stops = [], []
        for s, X in pieces:
            s = np.asarray(s, dtype=float)
            X = np.asarray(X, dtype=float)
            if starts and abs(s[0] - stops[-1]) > 1e-9:
                raise ValueError("pieces must be contiguous in s")
            self._splines.append(_fit(s, X, start_tangent))
            start_tangent = None
            starts.append(float(s[0]))
            stops.append(float(s[-1]))
        if not self._splines:
            raise ValueError("a path needs at least one piece")
        self._starts = tuple(starts)
        self._stops = tuple(stops)
        self._build_polynomials()
        self._build_grid(normal_share)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_waypoints(
        cls,
        poses: ArrayLike,
        limits: TimingLimits,
        *,
        stop_angle: float = math.radians(5.0),
        spacing: float = 0.01,
        normal_share: float = 0.5,
    ) -> PosePath:
        """Straight lines + slerp between waypoints (K, 7) [x, y, z, qw, qx, qy, qz].

        A corner where the direction in (p, rho * theta) space turns by more than `stop_angle`
        (rad) is a stop point; smaller corners are passed smoothly. `spacing` is the scaled
        distance between the slerp samples each spline is fitted to.
        """
        poses = np.array(poses, dtype=float)
        if poses.ndim != 2 or poses.shape[1] != 7:
            raise ValueError(f"poses must have shape (K, 7), got {poses.shape}")
        if len(poses) < 2:
            raise ValueError("a path needs at least 2 poses")
        p = _validate_positions(poses[:, :3], "poses")
        q = quat_make_continuous(_validate_quats(poses[:, 3:], "poses"))
        rho = limits.max_linear_velocity / limits.max_angular_velocity
        p, q, _ = _drop_duplicates(p, q, rho)
        rot = quat_to_rotvec(quat_multiply(q[1:], quat_conjugate(q[:-1])))  # world frame
        seg = np.concatenate([np.diff(p, axis=0), rho * rot], axis=1)  # scaled displacement
        seg_len = np.linalg.norm(seg, axis=1)
        direction = seg / seg_len[:, None]
        turn = np.arccos(np.clip(np.sum(direction[1:] * direction[:-1], axis=1), -1.0, 1.0))
        s0 = np.concatenate([[0.0], np.cumsum(seg_len)])

        pieces: list[tuple[Array, Array]] = []
        cur_s: list[Array] = []
        cur_X: list[Array] = []
        for i in range(len(seg)):
            angle = np.linalg.norm(rot[i])
            n = max(4, math.ceil(seg_len[i] / spacing), math.ceil(angle / 0.05))
            t = np.linspace(0.0, 1.0, n + 1)
            X = np.concatenate(
                [p[i] + t[:, None] * (p[i + 1] - p[i]), quat_slerp(q[i], q[i + 1], t)], 1
            )
            X[-1, 3:] = q[i + 1]
            first = 0 if not cur_s else 1
            cur_s.append(s0[i] + t[first:] * seg_len[i])
            cur_X.append(X[first:])
            if i == len(seg) - 1 or turn[i] > stop_angle:
                s_piece = np.concatenate(cur_s)
                s_piece[-1] = s0[i + 1]
                pieces.append((s_piece, np.concatenate(cur_X)))
                cur_s, cur_X = [], []
        return cls(pieces, limits, normal_share)

    @classmethod
    def from_samples(
        cls,
        positions: ArrayLike,
        quats: ArrayLike,
        limits: TimingLimits,
        *,
        normal_share: float = 0.5,
        refine: int = 2,
        start_tangent: ArrayLike | None = None,
    ) -> PosePath:
        """A smooth curve through dense samples (N, 3) and (N, 4), as one C2 spline piece.

        The quaternion signs are made continuous first; s is the scaled arc length of the spline
        (chord length, refined `refine` times by Gauss quadrature; once leaves it within about
        1e-4 of the arc length, which the speed caps, computed from the derivatives, allow for).
        `start_tangent`: dX/ds (7,) the curve must leave the first sample with (a re-plan that
        starts on the path being tracked: `tangent` of that path there, so that the command's
        velocity carries over; the first sample's quaternion sign is kept).
        """
        p = _validate_positions(positions, "positions")
        q = _validate_quats(quats, "quats")
        if len(p) != len(q):
            raise ValueError(f"{len(p)} positions but {len(q)} quaternions")
        if len(p) < 2:
            raise ValueError("a path needs at least 2 poses")
        q = quat_make_continuous(q)
        rho = limits.max_linear_velocity / limits.max_angular_velocity
        p, q, steps = _drop_duplicates(p, q, rho)
        X = np.concatenate([p, q], axis=1)
        s = np.concatenate([[0.0], np.cumsum(steps)])
        for _ in range(refine):  # re-parametrise on the spline's own arc length
            s = spline_arc_length(*_fit(s, X, start_tangent), _GAUSS_X, _GAUSS_W, rho)
        return cls([(s, X)], limits, normal_share, start_tangent)

    # ------------------------------------------------------------------ construction helpers
    def _build_polynomials(self) -> None:
        brk: list[float] = []
        coef: list[Array] = []
        piece_iv: list[tuple[int, int]] = []
        for x, c in self._splines:
            lo = len(brk)
            brk.extend(x[:-1].tolist())
            coef.append(np.transpose(c, (1, 0, 2)))  # (intervals, 4, 7), highest power first
            piece_iv.append((lo, len(brk)))
        self._brk_array = np.array(brk)
        self._brk_array.flags.writeable = False
        self._brk = memoryview(self._brk_array)
        self._coef = np.ascontiguousarray(np.concatenate(coef, axis=0))
        self._coef.flags.writeable = False
        self._piece_iv = tuple(piece_iv)

    def _build_grid(self, share: float) -> None:
        lim = self._lim
        grids, caps, pos, quat, piece_of, piece_grid = [], [], [], [], [], []
        max_dp, max_ws = 1.0, 1.0 / self._rho
        an_lin = share * lim.max_linear_acceleration
        an_ang = share * lim.max_angular_acceleration
        for k, (x, c) in enumerate(self._splines):
            g, p, q, sp, sw, cp, cw = spline_grid(x, c, _GRID_PER_INTERVAL)
            max_dp, max_ws = max(max_dp, sp.max()), max(max_ws, sw.max())
            cap = speed_caps(sp, sw, cp, cw, lim.max_linear_velocity, lim.max_angular_velocity,
                             an_lin, an_ang)  # fmt: skip
            start = sum(len(a) for a in grids)
            piece_grid.append((start, start + len(g)))
            grids.append(g)
            caps.append(cap)
            pos.append(p)
            quat.append(q)
            piece_of.append(np.full(len(g), k))
        self._tangential_acc = min(
            (lim.max_linear_acceleration - an_lin) / max_dp,
            (lim.max_angular_acceleration - an_ang) / max_ws,
        )
        a_t = self._tangential_acc
        self._lookahead = 1.1 * _braking_distance(lim.max_linear_velocity, a_t, a_t, lim.max_jerk)
        self._lookahead += 0.002
        win = [lookahead_min(g, cap, self._lookahead) for g, cap in zip(grids, caps, strict=True)]
        self._grid_s = np.concatenate(grids)
        self._grid_cap = np.concatenate(caps)
        win_cap = np.concatenate(win)
        self._grid_pos = np.concatenate(pos)
        self._grid_quat = np.concatenate(quat)
        self._grid_piece = np.concatenate(piece_of)
        self._piece_grid = tuple(piece_grid)
        for a in (self._grid_s, self._grid_cap, win_cap, self._grid_pos, self._grid_quat,
                  self._grid_piece):  # fmt: skip
            a.flags.writeable = False
        # bisected and indexed every step: memoryviews give Python floats on indexing, as lists
        # would, and from_array makes them without building the 900 float objects of lists
        self._grid_s_view = memoryview(self._grid_s)
        self._win_cap = memoryview(win_cap)

    # ------------------------------------------------------------------ properties
    @property
    def length(self) -> float:
        """Total scaled arc length."""
        return self._stops[-1]

    @property
    def stops(self) -> tuple[float, ...]:
        """Sorted s of the stop points, the end included (the start, s = 0, is not listed)."""
        return self._stops

    @property
    def n_pieces(self) -> int:
        return len(self._stops)

    @property
    def limits(self) -> TimingLimits:
        return self._lim

    @property
    def rho(self) -> float:
        """Length scale of rotations (m/rad): v_max / omega_max."""
        return self._rho

    @property
    def tangential_acceleration(self) -> float:
        """Bound on |s_ddot| that, with the curvature cap, keeps both acceleration limits."""
        return self._tangential_acc

    @property
    def lookahead(self) -> float:
        """Window (in s) over which the speed cap takes the minimum: covers a full stop."""
        return self._lookahead

    @property
    def start_pose(self) -> Array:
        return self._pose_at(self._starts[0], 0)

    @property
    def end_pose(self) -> Array:
        """[x, y, z, qw, qx, qy, qz] at s = length (quaternion sign continuous along the path)."""
        return self._pose_at(self.length, self.n_pieces - 1)

    @property
    def cap_grid(self) -> tuple[Array, Array]:
        """(s, v_curv(s)): the per-s speed cap before the look-ahead minimum."""
        return self._grid_s, self._grid_cap

    def _pose_at(self, s: float, piece: int) -> Array:
        p, q, *_ = self.evaluate(s, 0.0, 0.0, piece)
        out = np.concatenate([p, q])
        out.flags.writeable = False
        return out

    # ------------------------------------------------------------------ queries
    def piece_of(self, s: float) -> int:
        """Index of the piece holding s; at a stop point, the piece that starts there."""
        return min(bisect_right(self._stops, s), len(self._stops) - 1)

    def speed_cap(self, s: float, piece: int | None = None) -> float:
        """Max s_dot allowed now: min of v_curv over [s, s + lookahead] within the piece."""
        if piece is None:
            piece = self.piece_of(s)
        lo, hi = self._piece_grid[piece]
        k = bisect_right(self._grid_s_view, s, lo, hi) - 1
        return self._win_cap[lo if k < lo else k]

    def evaluate(
        self, s: float, s_dot: float = 0.0, s_ddot: float = 0.0, piece: int | None = None
    ) -> Pose:
        """(position, quat, lin_vel, ang_vel, lin_acc, ang_acc) in the world frame at s.

        `piece` selects the spline piece (default: the one holding s); outside its s range the
        piece's end polynomial is extrapolated, which the timing uses if it overshoots a stop.
        """
        i = self._interval(s, piece)
        out = pose_state(self._coef, i, s - self._brk[i], s_dot, s_ddot)
        return out[0:3], out[3:7], out[7:10], out[10:13], out[13:16], out[16:19]

    def tangent(self, s: float) -> Array:
        """dX/ds (7,) at s of the spline's 7 numbers (position, un-normalised quaternion), in the
        piece holding s: what `from_samples(start_tangent=...)` takes to continue this path."""
        i = self._interval(s)
        x = s - self._brk[i]
        return np.array((3.0 * x * x, 2.0 * x, 1.0, 0.0)) @ self._coef[i]

    def _interval(self, s: float, piece: int | None = None) -> int:
        """The polynomial interval of `piece` (default: the one holding s) that holds s, or
        the piece's first or last one beyond its ends."""
        if piece is None:
            piece = self.piece_of(s)
        lo, hi = self._piece_iv[piece]
        return max(bisect_right(self._brk, s, lo, hi) - 1, lo)

    def poses(self, s: ArrayLike) -> Array:
        """(len(s), 7) poses [p, q] at the scaled arc lengths s, at once: `evaluate(s)[:2]` of each
        (in the piece holding it; past the ends, the end polynomials extrapolated)."""
        s = np.asarray(s, dtype=float).ravel()
        stops, iv = np.asarray(self._stops), np.asarray(self._piece_iv, dtype=np.int64)
        return spline_poses(s, stops, self._brk_array, iv, self._coef)

    def project(self, position: ArrayLike, quat: ArrayLike, near: float | None = None) -> float:
        """The s whose pose is nearest (in the scaled metric) to the given pose. `near`: a guess
        of that s (within a grid step, about 1/4 of a sample spacing): only the grid points
        around it are refined, unless the pose turns out farther than 1 mm (scaled) from the
        path there, when the whole grid is searched."""
        p = np.asarray(position, dtype=float).reshape(3)
        q = np.asarray(quat, dtype=float).reshape(4)
        q = q / np.linalg.norm(q)
        grid = self._grid_s_view
        n = len(grid)
        if near is not None:
            k = min(max(bisect_right(grid, near) - 1, 0), n - 1)
            # from a good guess two Gauss-Newton steps suffice (searched in [grid k-1, grid k+1])
            best_s, best_d = self._refine(p, q, k, near, iterations=2)
            if best_d < _NEAR_D2:
                return best_s
        rho2 = self._rho**2
        dots = np.abs(self._grid_quat @ q)
        ang = 2.0 * np.arccos(np.minimum(dots, 1.0))
        d2 = np.sum((self._grid_pos - p) ** 2, axis=1) + rho2 * ang**2
        k = int(np.argmin(d2))
        cands = [k]
        for j in (k - 1, k + 1):  # a stop point is on the grid twice (end and start of pieces)
            if 0 <= j < n and grid[j] == grid[k]:
                cands.append(j)
        return self._best_of(p, q, cands)[0]

    def _best_of(self, p: Array, q: Array, cands: list[int]) -> tuple[float, float]:
        """(s, squared scaled distance) of the best refinement from the grid points `cands`."""
        best_s, best_d = self._grid_s_view[cands[0]], math.inf
        for c in cands:
            s, d = self._refine(p, q, c)
            if d < best_d:
                best_s, best_d = s, d
        return best_s, best_d

    def _refine(
        self, p: Array, q: Array, k: int, s0: float | None = None, iterations: int = 10
    ) -> tuple[float, float]:
        """Gauss-Newton on the scaled pose residual around grid point k (from s0, default the
        grid point's s), within its piece (compiled, spline_kernels.refine_projection: it runs
        in the control loop whenever a new path is switched in; 43 us in Python)."""
        piece = int(self._grid_piece[k])
        glo, ghi = self._piece_grid[piece]
        lo = self._grid_s_view[max(k - 1, glo)]
        hi = self._grid_s_view[min(k + 1, ghi - 1)]
        s = self._grid_s_view[k] if s0 is None else min(max(s0, lo), hi)
        ilo, ihi = self._piece_iv[piece]
        return refine_projection(self._coef, self._brk_array, ilo, ihi, s, lo, hi, p, q,
                                 self._rho**2, iterations)  # fmt: skip

    # ------------------------------------------------------------------ packing
    def to_array(self) -> Array:
        """The whole path as one flat float64 array (`from_array` rebuilds it without fitting):
        how the planner process sends paths to the control loop, which rebuilds them between two
        control steps. Its few scalars first, then the pieces' ranges, then the polynomials and
        the grid; the timing limits are not in it."""
        n_iv, n_grid, n_pieces = len(self._coef), len(self._grid_s), len(self._stops)
        head = (n_iv, n_grid, n_pieces, self._rho, self._tangential_acc, self._lookahead)
        ranges = np.array((self._piece_iv, self._piece_grid), dtype=float).ravel()
        parts = (head, self._starts, self._stops, ranges, self._coef, self._grid_s,
                 self._grid_cap, self._grid_pos, self._grid_quat, self._grid_piece, self._brk_array,
                 self._win_cap)  # fmt: skip
        return np.concatenate([np.asarray(a, dtype=float).ravel() for a in parts])

    @classmethod
    def from_array(cls, flat: Array, limits: TimingLimits) -> PosePath:
        """The path `to_array` packed, for `limits` (those it was built with). `flat` is kept and
        made read-only: the path's arrays, and the memoryviews of its breaks, grid and caps, are
        views of it."""
        n_iv, n_grid, n_p = (int(v) for v in flat[:3].tolist())
        k = 6 + 2 * n_p  # past the scalars, the starts and the stops
        r = k + 4 * n_p  # past the pieces' interval and grid ranges
        if len(flat) != r + 29 * n_iv + 11 * n_grid:
            raise ValueError(f"a packed path of {len(flat)} numbers does not match its header")
        path = cls.__new__(cls)
        path._lim = limits
        head = flat[:r].tolist()
        path._rho, path._tangential_acc, path._lookahead = head[3:6]
        path._starts, path._stops = tuple(head[6 : 6 + n_p]), tuple(head[6 + n_p : k])
        ranges = [int(v) for v in head[k:r]]
        pairs = tuple(zip(ranges[0::2], ranges[1::2], strict=True))
        path._piece_iv, path._piece_grid = pairs[:n_p], pairs[n_p:]
        flat.flags.writeable = False
        o = r + 28 * n_iv
        path._coef = flat[r:o].reshape(n_iv, 4, 7)
        path._grid_s, o = flat[o : o + n_grid], o + n_grid
        path._grid_cap, o = flat[o : o + n_grid], o + n_grid
        path._grid_pos, o = flat[o : o + 3 * n_grid].reshape(n_grid, 3), o + 3 * n_grid
        path._grid_quat, o = flat[o : o + 4 * n_grid].reshape(n_grid, 4), o + 4 * n_grid
        path._grid_piece, o = flat[o : o + n_grid].astype(np.int64), o + n_grid
        path._grid_piece.flags.writeable = False
        path._brk_array, o = flat[o : o + n_iv], o + n_iv
        path._brk = memoryview(path._brk_array)
        path._win_cap = memoryview(flat[o : o + n_grid])
        path._grid_s_view = memoryview(path._grid_s)
        path._splines = []
        return path

    def __reduce__(self) -> tuple:
        """Pickled as its packed array and limits (the default pickle of its ten arrays and lists
        took 5x longer)."""
        return (PosePath.from_array, (self.to_array(), self._lim))
