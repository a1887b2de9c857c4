"""Geodesic queries on the cached latent graph (paper Sec. IV-C, docs/design.md section 4).

Start and goal poses are encoded (encoder mean). The search enters the graph from the start's
code along straight segments to the 3 x 3 nodes around it and leaves it the same way to either
of the goal's two codes (one per sign of its quaternion), so one search keeps the shorter
geodesic. The node path is then shortcut (runs of nodes replaced by a straight latent segment
where that is no longer, which removes the grid's zig-zag) and smoothed by a monotone cubic
through the remaining points, parametrised by cumulative Riemannian length, sampled, refined
into a discrete geodesic with its ends and via points fixed (planner.curve_refine; unless
refine_iterations is 0) and decoded into positions and unit quaternions (w first). Decoded, at
run time, means interpolated on the
graph's decoded field (LatentGraph.interpolate: within 0.1 mm and 0.01 degrees of the model's
decoder, 30-40 times faster), and decoded by the model only where a point lies outside the
graph's box. Run time uses numpy, scipy and compiled code only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from geometry.spheres import Spheres
from model.manifold_tolerance import Limits, format_length, pose_errors
from planner.ambient import etas
from planner.curve_length import pair_lengths, segment_lengths
from planner.graph_search import astar
from planner.latent_graph import CUT_FACTOR, LatentGraph, check_obstacles
from planner.numpy_vae import Decoded, NumpyVAE
from planner.pchip import pchip

# the shortcut's candidate runs, in nodes (planner.geodesic.GeodesicPlanner._shortcut)
RUNS = (2, 4, 8, 16)
# a shortcut counts as no longer than the path through its points up to this factor: equal up
# to rounding, as along a grid line, where the straight segment's samples are the path's nodes
NO_LONGER = 1.0 + 1e-9
# the refinement of the smoothed curve (planner.curve_refine): Levenberg-Marquardt steps, and the
# polyline it moves: points REFINE_STEP x the interpolation grid's step apart (at least
# REFINE_MIN_SEGMENTS segments a piece, at most REFINE_POINTS points), each segment sampled
# REFINE_SUB times. Measured on 10 random grasp pairs: the graph geodesic 0.5-12.9% longer than
# the spline-energy one without it (2 over 5%), within 1.9% with it (3 of them shorter); the
# grasp demos' geodesics within 5 degrees of them on 7 of 8 before, 8 of 8 after. With 8 segments
# at least, the shortest pair stayed 4.9% over; with samples twice as dense, one grasp geodesic
# settled in another valley (8.3 degrees off its demo)
REFINE_ITERATIONS = 10
REFINE_STEP = 2.0
REFINE_SUB = 2
REFINE_MIN_SEGMENTS = 16
REFINE_POINTS = 200


class PlanningError(ValueError):
    """No geodesic: bad input or the goal cannot be reached (one-line message)."""


@dataclass(frozen=True)
class Geodesic:
    """A planned motion: N samples of the smoothed, decoded geodesic."""

    position: np.ndarray  # (N, P) metres
    orientation: np.ndarray  # (N, Q) unit, w first, sign continuous along the path
    latent: np.ndarray  # (N, 2) the latent curve
    arc_length: np.ndarray  # (N,) cumulative TCP path length, metres
    length: float  # Riemannian length of the sampled curve, obstacles' metric (run-time decoding)
    graph_length: float  # length of the graph's node path
    goal_sign: int  # +1: the goal quaternion as given, -1: its negative
    half: int = 1  # the half-plane whose graph it was planned on (LatentGraph.half)
    warnings: tuple[str, ...] = field(default=())


class GeodesicPlanner:
    """Plans on a LatentGraph of a model; obstacles are set on the planner, not per query."""

    def __init__(
        self,
        vae: NumpyVAE,
        graph: LatentGraph,
        samples: int = 200,
        off_manifold: Limits | None = None,
        mirror: LatentGraph | None = None,
        refine_iterations: int = REFINE_ITERATIONS,
    ) -> None:
        """mirror: a graph over the other half-plane (LatentGraph(..., half=-1)); then every
        query is searched in both and the shorter is kept (the q and -q clusters are the same
        poses, but their decodings differ). refine_iterations: steps of the refinement of the
        smoothed curve into a discrete geodesic (planner.curve_refine; 0: none). off_manifold:
        the reconstruction errors beyond which a pose gets a warning (the skill's
        ManifoldTolerance.warn; None: no warnings)."""
        if samples < 2:
            raise ValueError(f"samples must be at least 2 (got {samples})")
        if refine_iterations < 0:
            raise ValueError(f"refine_iterations must be non-negative (got {refine_iterations})")
        self.refine_iterations = int(refine_iterations)
        self.vae, self.graph, self.samples = vae, graph, int(samples)
        self._graphs = (graph,) if mirror is None else (graph, mirror)
        self._g = graph  # the graph the current query works on
        self.off_manifold = off_manifold
        # (spheres, eta, hard, clearance) of the queries
        self._obstacles: tuple = (None, 0.0, False, 0.0)
        self._stale = [False] * len(self._graphs)  # graphs not yet re-weighted for them

    @property
    def graphs(self) -> tuple[LatentGraph, ...]:
        """The half-planes' graphs, with the current obstacles."""
        for g in self._graphs:
            self._sync(g)
        return self._graphs

    def set_obstacles(
        self,
        spheres: Spheres | None = None,
        eta: float | np.ndarray = 0.0,
        hard: bool = False,
        clearance: float = 0.0,
    ) -> None:
        """The obstacles of the following queries (planner.latent_graph.LatentGraph). Each
        graph is re-weighted when a query first searches it (a re-plan that stays in its
        half-plane re-weights one graph, not both)."""
        if spheres is None:
            spheres = Spheres.empty(self.vae.position_dim)
        eta = etas(spheres, eta)
        check_obstacles(spheres, eta, clearance, self.vae.position_dim)
        self._obstacles = (spheres, eta, bool(hard), float(clearance))
        self._stale = [True] * len(self._graphs)

    def _sync(self, g: LatentGraph) -> None:
        k = self._graphs.index(g)
        if self._stale[k]:
            g.set_obstacles(*self._obstacles)
            self._stale[k] = False

    # ---- queries ------------------------------------------------------------------------------

    def plan(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        via: Sequence[np.ndarray] = (),
        half: int | None = None,
        warn: bool = True,
        refine: int | None = None,
    ) -> Geodesic:
        """Geodesic from start to goal pose (P + Q values each: position, then unit quaternion
        w first), through the via poses in order. Searched in both half-planes' graphs, the
        shorter kept; `half` (+1 or -1): in that half-plane's graph only, unless it finds no
        path (a re-plan keeps to the half of the path it replaces: half the time, and the
        motion does not hop between the two clusters' decodings from one re-plan to the next).
        warn: check how well the model reconstructs each pose (Geodesic.warnings; a re-plan,
        which has no one to tell, skips it). refine: the refinement's steps for this query
        (None: the planner's refine_iterations)."""
        steps = self.refine_iterations if refine is None else int(refine)
        if steps < 0:
            raise ValueError(f"refine must be non-negative (got {refine})")
        poses = [self._check_pose(p, name) for p, name in
                 [(start, "start"), *((v, f"via {i}") for i, v in enumerate(via)),
                  (goal, "goal")]]  # fmt: skip
        codes = self._codes([p for p, _ in poses])
        notes = self._off_manifold(poses, codes[:, 0]) if warn and self.off_manifold else []
        best, unreachable = None, None
        order = sorted(self._graphs, key=lambda g: g.half != half)  # the preferred half first
        for g in order:  # search in each half-plane's graph, keep the shorter smoothed path
            self._sync(g)
            self._g = g
            legs, graph_length, sign, missed = self._search_legs(poses, codes, np.inf)
            if missed is not None:
                unreachable = unreachable or missed
                continue
            geo = self._finish(legs, graph_length, sign, tuple(notes), steps)
            if best is None or geo.length < best.length:
                best = geo
            if half is not None:
                break
        if best is None:
            raise PlanningError(f"{unreachable}: not reachable on the graph (obstacles?)")
        self._g = next(g for g in self._graphs if g.half == best.half)
        return best

    def _finish(self, legs: list, graph_length: float, sign: int, notes: tuple,
                refine: int) -> Geodesic:  # fmt: skip
        """The node paths of the legs on the active graph, shortcut, joined and smoothed.
        (The halves are compared on this, not on their node paths' lengths: on 2 of 10 random
        grasp pairs the half with the shorter node path gave the longer smooth path, by 15-23%.)"""
        smoothed = []
        for k, (z0, path, z1) in enumerate(legs):
            points, seg = self._shortcut(z0, path, z1)
            smoothed.append((points if k == 0 else points[1:], seg))  # each via point stays
        points = np.concatenate([p for p, _ in smoothed])
        seg = np.concatenate([s for _, s in smoothed])
        vias = np.cumsum([len(p) for p, _ in smoothed])[:-1] - 1  # the via points' rows
        return self._smooth(points, seg, graph_length, sign, notes, vias, refine)

    def _codes(self, poses: list[np.ndarray]) -> np.ndarray:
        """(N, 2, d): the encoder means of each pose (x, q) and of (x, -q), in one call."""
        P, n = self.vae.position_dim, len(poses)
        x = np.stack([p[:P] for p in poses] * 2)
        q = np.stack([p[P:] for p in poses] + [-p[P:] for p in poses])
        return self.vae.encode(x, q).reshape(2, n, -1).transpose(1, 0, 2)

    def _search_legs(self, poses, codes: np.ndarray, bound: float) -> tuple:
        """([(z0, node path, z1) per leg], total length, goal sign, None) on the active graph,
        or (legs so far, inf, sign, the name of the first pose it cannot reach in a total
        shorter than `bound`, inf for any); codes: the poses' two codes each (._codes)."""
        z0 = codes[0, 0] if self._g.half * codes[0, 0, 0] >= 0 else codes[0, 1]  # as .code
        legs, total, sign = [], 0.0, 1
        for (_, name), goals in zip(poses[1:], codes[1:], strict=True):
            path, length, reached = self._search(z0, goals, bound - total)
            if not np.isfinite(length):
                return legs, np.inf, sign, name
            sign = 1 if reached == 0 else -1
            legs.append((z0, path, goals[reached]))
            z0 = goals[reached]
            total += length
        return legs, total, sign, None

    def code(self, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The latent code of a pose in the half-plane the graph covers: the encoder mean of
        (x, q) or, if that lies in the other half-plane, of (x, -q), the same pose."""
        z = self.vae.encode(x, q)[0]
        return z if self._g.half * z[0] >= 0 else self.vae.encode(x, -np.asarray(q))[0]

    def _search(
        self, z0: np.ndarray, goals: np.ndarray, bound: float
    ) -> tuple[np.ndarray, float, int]:
        """(node path, length, index of the goal reached): the shortest way from latent point z0
        into the graph (by the straight segments to the nodes around it), through it, and out
        to the nearer of `goals` (the goal's two codes, one per sign: one search finds the
        shorter); an empty path and inf if there is none shorter than `bound`."""
        g = self._g
        # only the goal's codes in this graph's half-plane: a code in the other lies outside the
        # graph's box, and its 3-sample exit link would cross the wall between the two clusters
        mine = np.flatnonzero(g.half * goals[:, 0] >= 0)
        if not len(mine):
            mine = np.arange(len(goals))
        links = self._links(np.vstack([z0, goals[mine]]))
        sources, source_cost = links[0]
        targets = np.concatenate([n for n, _ in links[1:]])
        target_cost = np.concatenate([c for _, c in links[1:]])
        groups = np.repeat(np.arange(len(mine)), [len(n) for n, _ in links[1:]])
        if not g.connects(sources[np.isfinite(source_cost)], targets[np.isfinite(target_cost)]):
            # walled off by the hard mode's cut: no search needed to tell
            return np.empty(0, dtype=np.int64), np.inf, int(mine[0])
        path, length, exit_k = astar(g.indptr, g.indices, g.weights, g.landmarks, sources,
                                     source_cost, targets, target_cost, groups, bound)  # fmt: skip
        reached = int(mine[0] if exit_k < len(links[1][0]) else mine[-1])
        return path, length, reached

    def _decode(self, z: np.ndarray) -> Decoded:
        """The decodings at latent points z (B, 2): interpolated on the active graph's field
        inside its box, the model's decoder for the points outside it."""
        g = self._g
        inside = g.inside(z)
        if inside.all():
            return g.interpolate(z)
        if not inside.any():
            return self.vae.decode(z)
        d = Decoded.stack([g.interpolate(z[inside]), self.vae.decode(z[~inside])])
        return d.take(np.argsort(np.r_[np.flatnonzero(inside), np.flatnonzero(~inside)]))

    def _links(self, codes: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """For each latent point: the nodes of the 3 x 3 block around it and the lengths of the
        straight segments to them (sampled at the point, the midpoint and the node; inf where a
        segment enters a hard obstacle's keep-out). One decoding for all."""
        g = self._g
        blocks = [g.block_around(z) for z in codes]
        sizes = [len(b) for b in blocks]
        nodes, owner = np.concatenate(blocks), np.repeat(np.arange(len(codes)), sizes)
        d = self._decode(np.vstack([codes, 0.5 * (codes[owner] + g.nodes[nodes])]))
        here, mid, node = d.take(owner), d.take(slice(len(codes), None)), g.decoded.take(nodes)
        cost = pair_lengths(here, mid, g.spheres, g.eta) + pair_lengths(mid, node, g.spheres, g.eta)
        if g.keep_out is not None:
            blocked = g.inside_keep_out(mid.mu, CUT_FACTOR) | g.inside_keep_out(here.mu, CUT_FACTOR)
            cost[blocked] = np.inf
        return list(zip(blocks, np.split(cost, np.cumsum(sizes)[:-1]), strict=True))

    def _shortcut(
        self, z0: np.ndarray, path: np.ndarray, z1: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(latent points, lengths of the segments between them): z0, the node path and z1 with
        runs of points dropped where the straight latent segment past them is no longer than the
        path through them, so that the grid's zig-zag goes and the curve through what is left
        stays in the valleys. Greedy: from each kept point the farthest of the candidates RUNS
        points on (or the end, if nearer) that is no longer is taken, else the next point.
        Compiled (LatentGraph.shortcut) when every point lies in the graph's box, here
        otherwise."""
        g = self._g
        points = np.vstack([z0, g.nodes[path], z1])
        ends = self._decode(np.stack([z0, z1]))
        dec = Decoded.stack([ends.take([0]), g.decoded.take(path), ends.take([1])])
        step = segment_lengths(dec, g.spheres, g.eta)
        if g.inside(points).all():
            kept, seg = g.shortcut(points, step, RUNS, NO_LONGER)
            return points[kept], seg
        kept, seg = greedy_shortcut(
            step, lambda i, j: self._straight_lengths(points[[i]], points[[j]])[0]
        )
        return points[kept], seg

    def _straight_lengths(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Riemannian lengths of the straight latent segments from each of a to the same row of
        b, sampled at about the grid's spacing and decoded at run time; inf where one enters a
        hard obstacle's keep-out. Those in the graph's box in one compiled pass
        (LatentGraph.straight_lengths), the others by _sampled_lengths."""
        g = self._g
        inside = g.inside(a) & g.inside(b)
        out = np.empty(len(a))
        out[inside] = g.straight_lengths(a[inside], b[inside])
        if not inside.all():
            out[~inside] = self._sampled_lengths(a[~inside], b[~inside])
        return out

    def _sampled_lengths(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """_straight_lengths in numpy, sample arrays and all (for segments off the box)."""
        g = self._g
        counts = np.maximum(2, np.ceil(np.linalg.norm(b - a, axis=1) / g.spacing).astype(int) + 1)
        starts = np.r_[0, np.cumsum(counts)[:-1]]
        frac = (np.arange(counts.sum()) - np.repeat(starts, counts)) / np.repeat(counts - 1, counts)
        z = np.repeat(a, counts, axis=0) + frac[:, None] * np.repeat(b - a, counts, axis=0)
        d = self._decode(z)
        seg = segment_lengths(d, g.spheres, g.eta)
        out = np.add.reduceat(seg, starts)  # each run's sum; the joints between runs excluded:
        joints = np.cumsum(counts)[:-1] - 1
        out[:-1] -= seg[joints]
        if g.keep_out is not None:
            bad = g.inside_keep_out(d.mu, CUT_FACTOR)  # the margin the graph's cut keeps
            out[np.add.reduceat(bad.astype(int), starts) > 0] = np.inf
        return out

    def _smooth(
        self, points: np.ndarray, seg: np.ndarray, graph_length: float, sign: int, notes,
        vias: np.ndarray, refine: int,
    ) -> Geodesic:  # fmt: skip
        """A monotone cubic (PCHIP) through the latent points and their segments' midpoints, on
        cumulative Riemannian length, decoded; the polyline instead if the curve enters a hard
        obstacle's keep-out. (Measured on 10 random grasp pairs: a natural cubic spline through
        the node path was within 5% of the spline-energy length on 5, this on 9.) Then, where
        the curve lies in the graph's box, refined (_refined, `refine` steps; 0: not) between
        the fixed points `vias` (rows of `points`), unless that enters a keep-out the curve
        kept."""
        if len(points) == 1:
            points, seg = np.repeat(points, 2, axis=0), np.zeros(1)
        t = np.r_[0.0, np.cumsum(np.maximum(seg, 1e-12))]
        fixed = [(t[k], points[k]) for k in (0, *vias, len(points) - 1)]  # (parameter, point)
        if len(points) > 2:  # the midpoints too, so that the curve hugs the straight segments
            mids = 0.5 * (points[:-1] + points[1:])
            points = np.vstack([np.stack([points[:-1], mids], 1).reshape(-1, points.shape[1]),
                                points[-1:]])  # fmt: skip
            t = np.r_[np.stack([t[:-1], 0.5 * (t[:-1] + t[1:])], 1).ravel(), t[-1]]
        u = np.linspace(0.0, t[-1], self.samples)
        for latent in _interpolations(t, points, u):
            d = self._decode(latent)
            if not self._g.violates_keep_out(d.mu):
                break
        else:
            notes = (*notes, "the smoothed path enters an obstacle's keep-out distance")
        if refine and self._g.inside(latent).all():
            pieces = [np.vstack([za, latent[(u > ta) & (u < tb)], zb])
                      for (ta, za), (tb, zb) in pairwise(fixed)]  # fmt: skip
            refined = self._refined(pieces, refine)
            d_refined = self._g.interpolate(refined)
            if not self._g.violates_keep_out(d_refined.mu) or self._g.violates_keep_out(d.mu):
                latent, d = refined, d_refined
        q = d.m.copy()
        flips = np.cumprod(np.r_[1.0, np.sign(np.sum(q[1:] * q[:-1], axis=1) + 1e-300)])
        q *= flips[:, None]  # a continuous sign along the path (q and -q are one orientation)
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(d.mu, axis=0), axis=1))]
        return Geodesic(
            position=d.mu, orientation=q, latent=latent, arc_length=arc,
            length=float(segment_lengths(d, self._g.spheres, self._g.eta).sum()),
            graph_length=float(graph_length), goal_sign=sign, half=self._g.half, warnings=notes,
        )  # fmt: skip

    def _refined(self, pieces: list[np.ndarray], steps: int) -> np.ndarray:
        """The latent curve given in pieces (each (k, 2), in the active graph's box, from one
        fixed point, the start or a via point, to the next), each refined into a discrete
        geodesic (LatentGraph.refine, `steps` steps), joined and resampled at even Riemannian
        length."""
        g = self._g
        frac = np.arange(REFINE_SUB) / REFINE_SUB  # the polyline's samples, as the refinement's
        dense = []
        for piece in pieces:
            arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(piece, axis=0), axis=1))]
            n = int(np.clip(np.ceil(arc[-1] / (REFINE_STEP * g.field_step)),
                            REFINE_MIN_SEGMENTS, REFINE_POINTS - 1)) + 1  # fmt: skip
            u = np.linspace(0.0, arc[-1], n)
            points = np.stack([np.interp(u, arc, piece[:, k]) for k in range(2)], axis=1)
            points = g.refine(points, REFINE_SUB, steps)
            run = points[:-1, None] * (1.0 - frac)[:, None] + points[1:, None] * frac[:, None]
            dense.append(run.reshape(-1, 2))
        dense = np.vstack([*dense, pieces[-1][-1:]])
        step = segment_lengths(g.interpolate(dense), g.spheres, g.eta)
        cum = np.r_[0.0, np.cumsum(np.maximum(step, 1e-15))]
        u = np.linspace(0.0, cum[-1], self.samples)
        return np.stack([np.interp(u, cum, dense[:, k]) for k in range(2)], axis=1)

    # ---- input --------------------------------------------------------------------------------

    def _check_pose(self, pose: np.ndarray, name: str) -> tuple[np.ndarray, str]:
        P, Q = self.vae.position_dim, self.vae.orientation_dim
        p = np.array(pose, dtype=float).ravel()  # a copy: the caller's pose is not normalised
        if p.shape != (P + Q,):
            raise PlanningError(
                f"{name}: needs {P + Q} values (position {P}, quaternion {Q}), got {p.size}"
            )
        if not np.all(np.isfinite(p)):
            raise PlanningError(f"{name}: values must be finite")
        n = float(np.linalg.norm(p[P:]))
        if abs(n - 1.0) > 1e-3:
            raise PlanningError(f"{name}: the quaternion must have unit length (norm {n:.4g})")
        p[P:] /= n
        return p, name

    def _off_manifold(self, poses, codes: np.ndarray) -> list[str]:
        """A warning for each pose whose reconstruction through the model (from its code, the
        encoder mean, decoded in one call for all) is poor."""
        err_m, err_deg = pose_errors(self.vae, np.stack([p for p, _ in poses]), codes)
        lim = self.off_manifold
        return [
            f"{name}: off the learned manifold (reconstruction error {format_length(e_m)}, "
            f"{e_deg:.1f} deg; the skill's warning: {lim.describe()}); the geodesic starts from "
            "its nearest learned pose"
            for (_, name), e_m, e_deg in zip(poses, err_m, err_deg, strict=True)
            if lim.exceeded(e_m, e_deg)
        ]


def greedy_shortcut(
    step: np.ndarray, straight: Callable[[int, int], float]
) -> tuple[np.ndarray, np.ndarray]:
    """decoded_field.greedy_shortcut in Python, for points off the graph's box: (indices of
    the points kept, lengths of the segments between them), given the path's lengths between
    n points, step (n - 1,), and `straight`(i, j), the length of the straight segment."""
    cum = np.r_[0.0, np.cumsum(step)]
    kept, seg, i, n = [0], [], 0, len(cum)
    while i < n - 1:
        nxt, length = i + 1, step[i]
        for j in dict.fromkeys(min(i + r, n - 1) for r in reversed(RUNS)):
            if j > i + 1:
                length_ij = straight(i, j)
                if length_ij <= NO_LONGER * (cum[j] - cum[i]):
                    nxt, length = j, length_ij
                    break
        kept.append(nxt)
        seg.append(length)
        i = nxt
    return np.array(kept), np.array(seg)


def _interpolations(t: np.ndarray, points: np.ndarray, u: np.ndarray):
    """Latent curves through `points` at parameters t, sampled at u: a monotone cubic (PCHIP,
    planner.pchip: C1, and between two points it stays in their box, so it does not overshoot
    out of a valley as a natural cubic spline through a zig-zag does), then the polyline."""
    if len(points) > 2:
        yield pchip(t, points, u)
    yield np.stack([np.interp(u, t, points[:, k]) for k in range(points.shape[1])], axis=1)
