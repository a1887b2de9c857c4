"""Geodesic re-planning for the control loop (paper Sec. IV-B/C, docs/design.md section 7).

Each re-plan starts at a pose a little ahead of the command on the path being tracked, plans the
geodesic from there to the goal with the obstacles' current positions in the ambient metric, and
joins it onto the tracked path: the new path is the old one up to that pose, then a cross-fade
over `blend` metres from the old path's continuation to the geodesic, then the geodesic. The
command, still on the shared part when the new path is switched in, never jumps, and the path
keeps its direction at the join. The decoded geodesic ends a few millimetres off the goal (the
decoder's reconstruction error): that offset fades in over the last `blend` metres, so the path
ends exactly at the goal (and the first path starts exactly at the start pose the same way).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from controller.pose_path import PosePath
from controller.quaternion import quat_make_continuous
from controller.robot_config import TimingLimits
from controller.spline_kernels import turn_rows
from controller.spline_kernels import warm_up as warm_up_splines
from geometry.spheres import Spheres
from planner.geodesic import Geodesic, GeodesicPlanner, PlanningError
from planner.latent_graph import CUT_FACTOR

MAX_CHECKS = 400  # path samples `clear_ahead` checks at most
END_GAP = 0.02  # m: a keep-out shrunk to leave the start and goal out keeps this far from both
MIN_RADIUS = 0.005  # m: no planner sphere is shrunk below this


def leaving_ends(spheres: Spheres, ends: list[np.ndarray], cut: float) -> Spheres:
    """The planner spheres, each shrunk where the start or the goal position (`ends`) lies
    within its keep-out (radius + `cut`, the hard graph's cut) to leave both END_GAP outside it.
    A keep-out holding an end walls the goal off: the plan then falls back to the soft metric
    and runs through the sphere, and the QP holds the arm in front of it. An arm held there has
    its hand within the inflated sphere, so each re-plan from it would fail the same way.
    Shrunk, the keep-out still takes the path round the sphere as far as the ends allow."""
    radius = spheres.radius.copy()
    for k, c in enumerate(spheres.position):
        near = min(float(np.linalg.norm(e - c)) for e in ends)
        if near < radius[k] + cut + END_GAP:
            radius[k] = max(near - cut - END_GAP, MIN_RADIUS)
    return Spheres(spheres.position, spheres.velocity, spheres.acceleration, radius)


@dataclass(frozen=True)
class ReplanSettings:
    """How obstacles enter the planner and how new paths are joined (SI units)."""

    eta: float = 20.0  # cost scale of the obstacles' ambient metric
    inflate: float = 0.08  # the planner's sphere = obstacle radius + inflate (hand + margin)
    clearance: float = 0.015  # hard mode: the path keeps this beyond each inflated sphere
    lead_time: float = 0.03  # s: join this far ahead of the command (at its current speed)
    min_lead: float = 0.01  # scaled arc length: join at least this far ahead
    blend: float = 0.05  # m: the decoder's end offsets fade out over this arc length
    finish: float = 0.05  # scaled arc length: no re-plans this close to the goal
    moved: float = 0.0001  # m: an obstacle that moved less than this since the last plan has not
    spacing: float = 0.01  # scaled arc length between the samples a path is fitted through
    keep_clear: bool = True  # keep the tracked path while it keeps out of every sphere
    # a moving sphere's keep-out holds only as far ahead as the arm gets before the sphere has
    # moved by its planner radius (Replanner.planned), and only until it has (a path bent round
    # it is re-planned then: Replanner.shape_is_stale); False: wherever and whenever it is
    horizon: bool = True
    # m/s: a sphere faster than this is left to the safety filter (None: every sphere is
    # planned round; docs/safety.md, "Reaching the goal", weighs the two)
    plan_speed: float | None = None
    # steps of the refinement (planner.curve_refine) of a first path: the one a motion sets out
    # on, and each new leg's (None: the planner's own refine_iterations, which re-plans use)
    refine_first: int | None = None


@dataclass
class ReplanStats:
    """Counts and wall times of the re-plans (what summary.json's `planner` reports)."""

    replans: int = 0
    hard: int = 0  # planned with the hard keep-out
    soft: int = 0  # the keep-out walled the goal off: planned with the soft metric only
    failed: int = 0  # no path (kept tracking the last one)
    kept: int = 0  # the path being tracked still kept out of every sphere: not re-planned
    rejected: int = 0  # a path with non-finite values (never passed on)
    ms: list[float] = field(default_factory=list)


def fade(u: np.ndarray) -> np.ndarray:
    """Quintic smoothstep on [0, 1]: 0 at u <= 0, 1 at u >= 1, flat at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def _aligned(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Quaternion rows q with the sign that agrees with the rows (or row) ref."""
    sign = np.where(np.sum(q * ref, axis=-1, keepdims=True) >= 0, 1.0, -1.0)
    return q * sign


def rotation_between(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """(3,) the world-frame rotation vector from unit quaternion q_from to q_to (either sign):
    quat_to_rotvec(quat_multiply(_aligned(q_to, q_from), quat_conjugate(q_from))) to the last
    bit, in plain floats (a re-plan asks once or twice; numpy's two dozen calls took 150 us).
    The alignment needs no step of its own: negating q_to negates every product exactly, and
    the flip to w >= 0 below undoes it."""
    aw, ax, ay, az = q_to.tolist()
    bw, bx, by, bz = q_from.tolist()
    bx, by, bz = -bx, -by, -bz  # the conjugate
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt((x * x + y * y) + z * z)
    angle = 2.0 * float(np.arctan2(s, w))  # numpy's arctan2: libm's differs in the last bit
    scale = angle / max(s, 1e-300) if s > 1e-9 else 2.0 / max(w, 1e-300)
    return np.array([x * scale, y * scale, z * scale])


def _turned(q: np.ndarray, q_from: np.ndarray, q_to: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rows q turned by the share w of the rotation from q_from to q_to (world frame):
    quat_multiply(quat_from_rotvec(w[:, None] * r[None]), q), compiled (spline_kernels)."""
    return turn_rows(q, rotation_between(q_from, q_to), w)


def blend_ends(
    geo: Geodesic, start: np.ndarray | None, goal: np.ndarray, blend: float
) -> tuple[np.ndarray, np.ndarray]:
    """The geodesic's samples moved to end exactly at `goal` (and start at `start` unless None;
    poses x, y, z, qw, qx, qy, qz): the offsets fade out over `blend` metres of path."""
    p = geo.position.copy()
    q = quat_make_continuous(geo.orientation)
    arc = geo.arc_length
    L = max(float(arc[-1]), 1e-9)
    b = max(min(blend, 0.5 * L), 1e-9)
    w1 = fade((arc - (L - b)) / b)
    p += w1[:, None] * (goal[:3] - p[-1])
    q = _turned(q, q[-1], goal[3:], w1)
    if start is not None:
        w0 = 1.0 - fade(arc / b)
        p += w0[:, None] * (start[:3] - p[0])
        q = _turned(q, q[0], start[3:], w0)
    return p, q / np.linalg.norm(q, axis=1, keepdims=True)


def cross_fade(
    old: np.ndarray, p: np.ndarray, q: np.ndarray, arc: np.ndarray, blend: float
) -> tuple[np.ndarray, np.ndarray]:
    """From the old path's poses `old` (N, 7), sampled at the same arc lengths `arc` as the
    geodesic's samples p, q, to the geodesic: weight fade(arc / blend) on the geodesic."""
    w = fade(arc / max(blend, 1e-9))[:, None]
    q_old = _aligned(old[:, 3:], q)
    pos = (1.0 - w) * old[:, :3] + w * p
    quat = (1.0 - w) * q_old + w * q
    return pos, quat / np.linalg.norm(quat, axis=1, keepdims=True)


class Replanner:
    """Plans the first path and every re-plan of one motion from its start to `goal`."""

    def __init__(
        self,
        planner: GeodesicPlanner,
        goal: np.ndarray,
        limits: TimingLimits,
        settings: ReplanSettings | None = None,
    ) -> None:
        self.planner = planner
        self.goal = np.asarray(goal, dtype=float)
        self.limits = limits
        self.settings = settings or ReplanSettings()
        self.stats = ReplanStats()
        self.path: PosePath | None = None  # the last path handed out
        self.geodesic: Geodesic | None = None  # and the geodesic it ends with
        self._planned_at: np.ndarray | None = None  # obstacle centres of the last plan
        # the obstacles the last plan went round: index -> (centre then, planner radius)
        self._shaped_by: dict[int, tuple[tuple[float, ...], float]] = {}

    # ---- obstacles ------------------------------------------------------------------------
    def spheres(self, obstacles: Spheres) -> Spheres:
        """The planner's spheres: each obstacle, inflated; with `plan_speed` set, only those no
        faster than it (a blunter cut than `horizon`, off by default: docs/safety.md weighs
        it)."""
        return self.planned(obstacles)[1]

    def planned(self, obstacles: Spheres) -> tuple[list[int], Spheres, list[float]]:
        """(the obstacles' indices, their planner spheres, their horizons) of the obstacles the
        planner takes in (each inflated; `plan_speed`: only the slow enough). The horizon is how
        far ahead of the arm (m of path) the sphere's present place still says where it will
        be: R V / v, the way the command covers at its top speed V while the sphere, at its
        speed v, moves by its planner radius R (infinite at rest or with `horizon` off).
        Beyond that the sphere's keep-out is stale by the time the arm gets there: re-planned
        round a sphere circling near the goal, the command turned back with every lap; the
        safety filter, not the plan, keeps the arm from a sphere that does come back into its
        way, and the plan takes it in once it is near."""
        s = self.settings
        fast = math.inf if s.plan_speed is None else s.plan_speed
        top = self.limits.max_linear_velocity
        keep: list[int] = []
        radii: list[float] = []
        reach: list[float] = []
        for k, (v, r) in enumerate(zip(obstacles.velocity.tolist(), obstacles.radius.tolist(),
                                       strict=True)):  # fmt: skip
            speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            if speed > fast:
                continue
            radius = r + s.inflate
            keep.append(k)
            radii.append(radius)
            reach.append(math.inf if not s.horizon or speed == 0.0 else radius * top / speed)
        o = obstacles
        spheres = Spheres(o.position[keep], o.velocity[keep], o.acceleration[keep],
                          np.array(radii, dtype=float))  # fmt: skip
        return keep, spheres, reach

    def near_spheres(self, at: np.ndarray, obstacles: Spheres) -> tuple[list[int], Spheres]:
        """(the obstacles' indices, their planner spheres) that a plan from position `at` goes
        round: those whose keep-out the arm can reach within their horizon (`planned`)."""
        keep, spheres, reach = self.planned(obstacles)
        near = [j for j, (c, r, h) in enumerate(zip(spheres.position.tolist(),
                                                    spheres.radius.tolist(), reach, strict=True))
                if math.dist(at, c) - r <= h]  # fmt: skip
        return [keep[j] for j in near], spheres.take(near)

    def shape_is_stale(self, obstacles: Spheres) -> bool:
        """Whether an obstacle the path being tracked was planned round has since moved by its
        planner radius: the keep-out the path bends round no longer holds it, and the detour,
        still clear of where the sphere is now, is no longer needed (kept while clear, a long
        detour round a sphere circling near the goal left the arm crawling round it until the
        run's time was out: docs/safety.md)."""
        if not self.settings.horizon:
            return False
        now = obstacles.position.tolist()
        for k, (then, radius) in self._shaped_by.items():
            if k >= len(now) or math.dist(now[k], then) > radius:
                return True
        return False

    def obstacles_moved(self, obstacles: Spheres) -> bool:
        """Whether any obstacle centre moved by more than `moved` since the last plan. In plain
        floats: the real-time loop asks every cycle while no plan is in flight, and numpy's
        norm of a few rows took 30-50 us of the cycle (np.linalg.norm's value bit for bit)."""
        last = self._planned_at
        now = obstacles.position
        if last is None or last.shape != now.shape:
            return True
        moved = self.settings.moved
        for (x, y, z), (x0, y0, z0) in zip(now.tolist(), last.tolist(), strict=True):
            dx, dy, dz = x - x0, y - y0, z - z0
            if math.sqrt(dx * dx + dy * dy + dz * dz) > moved:
                return True
        return False

    def remember(self, obstacles: Spheres) -> None:
        """Take the obstacles' centres as those of the last plan (`obstacles_moved` compares)."""
        self._planned_at = obstacles.position.copy()

    # ---- planning -------------------------------------------------------------------------
    def _plan(
        self, start: np.ndarray, obstacles: Spheres, half: int | None = None,
        refine: int | None = None,
    ) -> Geodesic | None:  # fmt: skip
        """The geodesic from `start` with the hard keep-out, or with the soft metric alone when
        the keep-out walls the goal off; None (counted) when neither finds one. `half`: search
        that half-plane's graph first; `refine`: the refinement's steps (GeodesicPlanner.plan)."""
        st, s = self.stats, self.settings
        index, near = self.near_spheres(start[:3], obstacles)
        self._shaped_by = {k: (tuple(c), r) for k, c, r in zip(index, near.position.tolist(),
                                                                near.radius.tolist(),
                                                                strict=True)}  # fmt: skip
        spheres = leaving_ends(near, [start[:3], self.goal[:3]], CUT_FACTOR * s.clearance)
        self.remember(obstacles)
        for hard in (True, False) if len(spheres) else (False,):
            self.planner.set_obstacles(spheres, s.eta, hard=hard, clearance=s.clearance)
            try:
                geo = self.planner.plan(start, self.goal, half=half, warn=False, refine=refine)
            except PlanningError:
                continue
            st.hard += hard and len(spheres) > 0
            st.soft += not hard and len(spheres) > 0
            return geo
        st.failed += 1
        return None

    def first_path(self, start: np.ndarray, obstacles: Spheres) -> PosePath:
        """The path from the start pose (raises PlanningError when there is none)."""
        t0 = time.perf_counter()
        geo = self._plan(np.asarray(start, dtype=float), obstacles,
                         refine=self.settings.refine_first)  # fmt: skip
        if geo is None:
            raise PlanningError("no geodesic from the start pose to the goal")
        p, q = blend_ends(geo, np.asarray(start, dtype=float), self.goal, self.settings.blend)
        path = self._path_from(p, q, geo)
        if path is None:
            raise PlanningError("the planned path is not finite")
        self._record(t0)
        return path

    def replan(self, s: float, s_dot: float, obstacles: Spheres) -> PosePath | None:
        """A new path joined onto the current one ahead of the command at arc length `s` (speed
        `s_dot`), or None: no path yet, too close to the goal, no plan found, or the tracked
        path kept (clear and not stale; or stale, still clear, and the re-plan no shorter)."""
        path, st = self.path, self.settings
        if path is None or path.length - s < st.finish:
            return None
        t0 = time.perf_counter()
        stale = self.shape_is_stale(obstacles)
        clear = st.keep_clear and self.clear_ahead(s, obstacles)
        if clear and not stale:
            self.remember(obstacles)
            self.stats.kept += 1
            return None
        join = self.join_at(s, s_dot)
        if join <= s:
            return None
        # the shared part: samples of the current path from the command to the join pose
        n = max(2, math.ceil((join - s) / 0.005) + 1)
        shared = path.poses(np.linspace(s, join, n))
        # in the half-plane of the path being replaced (both are searched only if it has none)
        half = self.geodesic.half if self.geodesic is not None else None
        geo = self._plan(shared[-1], obstacles, half)
        if geo is None:
            return None
        if clear and float(geo.arc_length[-1]) >= self.way_left(join):
            # stale but clear, and the re-plan is no shorter: the detour is kept, and is now
            # bent round the spheres where this plan found them (_plan took them); replaced
            # by every way the forced re-plans found, the command wavered round spheres that
            # wander or circle about the path (docs/safety.md, "Reaching the goal")
            self.stats.kept += 1
            return None
        p, q = blend_ends(geo, None, self.goal, st.blend)
        # the cross-fade ends within the first half of the geodesic, so the path still ends at
        # the goal when little is left of it (near the pour, mostly rotation)
        blend = min(st.blend, 0.5 * float(geo.arc_length[-1]))
        fading = geo.arc_length < blend
        ahead = path.poses(np.minimum(join + geo.arc_length[fading], path.length))
        p[fading], q[fading] = cross_fade(ahead, p[fading], q[fading],
                                          geo.arc_length[fading], blend)  # fmt: skip
        new = self._path_from(np.vstack([shared[:-1, :3], p]), np.vstack([shared[:-1, 3:], q]),
                              geo, len(shared) - 1,
                              path.tangent(s))  # fmt: skip
        if new is not None:
            self._record(t0)
        return new

    def _ahead(self, path: PosePath, s: float) -> tuple[np.ndarray, np.ndarray]:
        """(arc lengths, TCP positions) of `path` from arc length `s` to its end, sampled every
        `spacing` (MAX_CHECKS samples at most)."""
        n = min(MAX_CHECKS, max(2, math.ceil((path.length - s) / self.settings.spacing) + 1))
        arc = np.linspace(s, path.length, n)
        return arc, path.poses(arc)[:, :3]

    def way_left(self, s: float) -> float:
        """The TCP's way (m) along the tracked path from arc length `s` to its end."""
        if self.path is None:
            return 0.0
        _, p = self._ahead(self.path, s)
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    def clear_ahead(self, s: float, obstacles: Spheres) -> bool:
        """Whether the path being tracked keeps out of every planner sphere, with the hard
        keep-out's clearance, from arc length `s` to its end (sampled every `spacing`; a moving
        sphere only within its horizon of `s`, `planned`). Such a
        path is kept: a re-plan would find much the same way, and every re-plan bends the
        command a little (re-planned every 10 ms while a sphere anywhere moved, the command
        crawled at 1-3 cm/s in front of a sphere 30 cm away)."""
        path, st = self.path, self.settings
        if path is None:
            return False
        arc, ahead = self._ahead(path, s)
        _, spheres, reach = self.planned(obstacles)
        for c, r, h in zip(spheres.position, spheres.radius.tolist(), reach, strict=True):
            within = arc - s <= h
            gap = np.linalg.norm(ahead[within] - c, axis=1) - r
            if float(gap.min()) < st.clearance:
                return False
        return True

    def warm_up(self, times: int = 2) -> None:
        """Plan from the current path's start a few times and forget the plans (in a forked
        planner process the first plans pay for copy-on-write page faults and cold caches:
        measured 60 and 36 ms against 10 ms after)."""
        warm_up_splines()  # the paths' compiled arithmetic too
        if self.path is None:
            return
        for g in self.planner.graphs:
            g.own_pages()
        start = self.path.start_pose
        for _ in range(times):
            try:
                self.planner.plan(start, self.goal)
            except PlanningError:
                return

    def join_at(self, s: float, s_dot: float) -> float:
        """Arc length of the current path where a re-plan asked for at (s, s_dot) joins it."""
        st = self.settings
        length = self.path.length if self.path is not None else s
        return min(s + max(st.min_lead, s_dot * st.lead_time), length - st.finish)

    def _path_from(
        self,
        p: np.ndarray,
        q: np.ndarray,
        geo: Geodesic,
        dense: int = 0,
        start_tangent: np.ndarray | None = None,
    ) -> PosePath | None:
        """The controller's path through the first `dense` samples (the shared part of a
        re-plan: the tracked path's own poses) and then the samples at least `spacing` apart
        (scaled arc length; the last one always): plenty for a C2 spline, at a fraction of the
        cost of all of them; None if not finite. The decoded samples are never all taken: 0.3-2
        mm apart and wobbling by a few mrad, a spline through each of them bent with every
        wobble, and its curvature held the command to 1.5-4 cm/s (docs/benchmarks.md).
        `start_tangent`: the tracked path's dX/ds at the first sample (a re-plan): the new path
        leaves it in the same direction at the same rate, so the command's velocity does not
        jump when it is switched in (with a free end it did: 8% of the speed in one step)."""
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            self.stats.rejected += 1
            return None
        rho = self.limits.max_linear_velocity / self.limits.max_angular_velocity
        dth = 2.0 * np.arccos(np.minimum(1.0, np.abs(np.sum(q[1:] * q[:-1], axis=1))))
        step = np.sqrt(np.sum(np.diff(p, axis=0) ** 2, axis=1) + (rho * dth) ** 2)
        arc = np.r_[0.0, np.cumsum(step)]
        grid = np.arange(0.0, arc[-1], self.settings.spacing)
        keep = np.unique(np.r_[np.arange(dense), np.searchsorted(arc, grid), len(p) - 1])
        path = PosePath.from_samples(p[keep], q[keep], self.limits, refine=1,
                                     start_tangent=start_tangent)  # fmt: skip
        self.path, self.geodesic = path, geo
        return path

    def _record(self, t0: float) -> None:
        self.stats.replans += 1
        self.stats.ms.append((time.perf_counter() - t0) * 1e3)
