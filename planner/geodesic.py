"""Geodesic queries on the cached latent graph (paper Sec. IV-C, DESIGN.md section 4).

Start and goal poses are encoded (encoder mean). The search enters the graph from the start's
code along straight segments to the 3 x 3 nodes around it and leaves it the same way to either
of the goal's two codes (one per sign of its quaternion), so one search keeps the shorter
geodesic. The node path is then shortcut (runs of nodes replaced by a straight latent segment
where that is no longer, which removes the grid's zig-zag) and smoothed by a monotone cubic
through the remaining points, parametrised by cumulative Riemannian length, sampled and decoded
into positions and unit quaternions (w first). Run time uses numpy, scipy and compiled code only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from planner.ambient import Sphere
from planner.curve_length import pair_lengths, segment_lengths
from planner.graph_search import astar
from planner.latent_graph import CUT_FACTOR, LatentGraph
from planner.numpy_vae import Decoded, NumpyVAE

# the shortcut's candidate runs, in nodes (planner.geodesic.GeodesicPlanner._shortcut)
RUNS = (2, 4, 8, 16)


class PlanningError(ValueError):
    """No geodesic: bad input or the goal cannot be reached (one-line message)."""


@dataclass(frozen=True)
class Geodesic:
    """A planned motion: N samples of the smoothed, decoded geodesic."""

    position: np.ndarray  # (N, P) metres
    orientation: np.ndarray  # (N, Q) unit, w first, sign continuous along the path
    latent: np.ndarray  # (N, 2) the latent curve
    arc_length: np.ndarray  # (N,) cumulative TCP path length, metres
    length: float  # Riemannian length of the sampled curve (with the obstacles' metric)
    graph_length: float  # length of the graph's node path
    goal_sign: int  # +1: the goal quaternion as given, -1: its negative
    warnings: tuple[str, ...] = field(default=())


class GeodesicPlanner:
    """Plans on a LatentGraph of a model; obstacles are set on the planner, not per query."""

    def __init__(
        self,
        vae: NumpyVAE,
        graph: LatentGraph,
        samples: int = 200,
        off_manifold_m: float = 0.02,
        off_manifold_deg: float = 10.0,
        mirror: LatentGraph | None = None,
    ) -> None:
        """mirror: a graph over the other half-plane (LatentGraph(..., half=-1)); then every
        query is searched in both and the shorter is kept (the q and -q clusters are the same
        poses, but their decodings differ)."""
        if samples < 2:
            raise ValueError(f"samples must be at least 2 (got {samples})")
        self.vae, self.graph, self.samples = vae, graph, int(samples)
        self.graphs = (graph,) if mirror is None else (graph, mirror)
        self._g = graph  # the graph the current query works on
        self.off_manifold_m, self.off_manifold_deg = off_manifold_m, off_manifold_deg

    def set_obstacles(
        self, spheres: Sequence[Sphere], hard: bool = False, clearance: float = 0.0
    ) -> int:
        """The obstacles of the following queries (planner.latent_graph.LatentGraph)."""
        return sum(g.set_obstacles(spheres, hard, clearance) for g in self.graphs)

    # ---- queries ------------------------------------------------------------------------------

    def plan(self, start: np.ndarray, goal: np.ndarray, via: Sequence[np.ndarray] = ()) -> Geodesic:
        """Geodesic from start to goal pose (P + Q values each: position, then unit quaternion
        w first), through the via poses in order."""
        poses = [self._check_pose(p, name) for p, name in
                 [(start, "start"), *((v, f"via {i}") for i, v in enumerate(via)),
                  (goal, "goal")]]  # fmt: skip
        notes = [w for p, name in poses for w in self._off_manifold(p, name)]
        best = None
        for g in self.graphs:  # search in each half-plane's graph, keep the shorter
            self._g = g
            found = self._search_legs(poses)
            if best is None or found[1] < best[1][1]:
                best = (g, found)
        self._g, (legs, graph_length, sign, unreachable) = best
        if unreachable is not None:
            raise PlanningError(f"{unreachable}: not reachable on the graph (obstacles?)")
        smoothed = []
        for k, (z0, path, z1) in enumerate(legs):
            points, seg = self._shortcut(z0, path, z1)
            smoothed.append((points if k == 0 else points[1:], seg))  # each via point stays
        points = np.concatenate([p for p, _ in smoothed])
        seg = np.concatenate([s for _, s in smoothed])
        return self._smooth(points, seg, graph_length, sign, tuple(notes))

    def _search_legs(self, poses) -> tuple:
        """([(z0, node path, z1) per leg], total length, goal sign, None) on the active graph,
        or (legs so far, inf, sign, the name of the first pose it cannot reach)."""
        P = self.vae.position_dim
        z0 = self.code(poses[0][0][:P], poses[0][0][P:])
        legs, total, sign = [], 0.0, 1
        for pose, name in poses[1:]:
            x, q = pose[:P], pose[P:]
            codes = self.vae.encode(np.stack([x, x]), np.stack([q, -q]))
            path, length, reached = self._search(z0, codes)
            if not np.isfinite(length):
                return legs, np.inf, sign, name
            sign = 1 if reached == 0 else -1
            legs.append((z0, path, codes[reached]))
            z0 = codes[reached]
            total += length
        return legs, total, sign, None

    def code(self, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The latent code of a pose in the half-plane the graph covers: the encoder mean of
        (x, q) or, if that lies in the other half-plane, of (x, -q), the same pose."""
        z = self.vae.encode(x, q)[0]
        return z if self._g.half * z[0] >= 0 else self.vae.encode(x, -np.asarray(q))[0]

    def _search(self, z0: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, float, int]:
        """(node path, length, index of the goal reached): the shortest way from latent point z0
        into the graph (by the straight segments to the nodes around it), through it, and out
        to the nearer of `goals` (the goal's two codes, one per sign: one search finds the
        shorter)."""
        g = self._g
        links = self._links(np.vstack([z0, goals]))
        sources, source_cost = links[0]
        targets = np.concatenate([n for n, _ in links[1:]])
        target_cost = np.concatenate([c for _, c in links[1:]])
        path, length, exit_k = astar(g.indptr, g.indices, g.weights, g.nodes, g.rho,
                                     sources, source_cost, targets, target_cost)  # fmt: skip
        reached = 0 if exit_k < len(links[1][0]) else 1
        return path, length, reached

    def _links(self, codes: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """For each latent point: the nodes of the 3 x 3 block around it and the lengths of the
        straight segments to them (sampled at the point, the midpoint and the node; inf where a
        segment enters a hard obstacle's keep-out). One decoder call for all."""
        g = self._g
        blocks = [g.block_around(z) for z in codes]
        mids = np.concatenate([0.5 * (z + g.nodes[b]) for z, b in zip(codes, blocks, strict=True)])
        d = self.vae.decode(np.vstack([codes, mids]))
        out, row = [], len(codes)
        for c, b in enumerate(blocks):
            mid = d.take(slice(row, row + len(b)))
            row += len(b)
            node = g.decoded.take(b)
            here = d.take(np.full(len(b), c))
            cost = pair_lengths(here, mid, g.spheres) + pair_lengths(mid, node, g.spheres)
            if g.keep_out is not None:
                cost[
                    g.inside_keep_out(mid.mu, CUT_FACTOR) | g.inside_keep_out(here.mu, CUT_FACTOR)
                ] = np.inf
            out.append((b, cost))
        return out

    def _shortcut(
        self, z0: np.ndarray, path: np.ndarray, z1: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(latent points, lengths of the segments between them): z0, the node path and z1 with
        runs of points dropped where the straight latent segment past them is no longer than the
        path through them, so that the grid's zig-zag goes and the curve through what is left
        stays in the valleys. Greedy: from each kept point the candidates RUNS points on (or the
        end, if nearer) are tried in one decoder call and the farthest good one is taken."""
        g = self._g
        points = np.vstack([z0, g.nodes[path], z1])
        ends = self.vae.decode(np.stack([z0, z1]))
        dec = Decoded.stack([ends.take([0]), g.decoded.take(path), ends.take([1])])
        step = segment_lengths(dec, g.spheres)
        cum = np.r_[0.0, np.cumsum(step)]
        n = len(points)
        kept, lengths, i = [0], [], 0
        while i < n - 1:
            cands = [j for j in sorted({min(i + r, n - 1) for r in RUNS}) if j > i + 1]
            best, best_len = i + 1, float(step[i])
            if cands:
                straight = self._straight_lengths(points[i], points[cands])
                for j, length in zip(cands, straight, strict=True):
                    if length <= cum[j] - cum[i]:
                        best, best_len = j, float(length)
            kept.append(best)
            lengths.append(best_len)
            i = best
        return points[kept], np.array(lengths)

    def _straight_lengths(self, a: np.ndarray, bs: np.ndarray) -> np.ndarray:
        """Riemannian lengths of the straight latent segments from a to each of bs, sampled at
        about the grid's spacing, in one decoder call (inf where one enters a hard obstacle's
        keep-out)."""
        g = self._g
        counts = np.maximum(2, np.ceil(np.linalg.norm(bs - a, axis=1) / g.spacing).astype(int) + 1)
        starts = np.r_[0, np.cumsum(counts)[:-1]]
        run = np.repeat(np.arange(len(bs)), counts)
        frac = (np.arange(counts.sum()) - starts[run]) / (counts[run] - 1)
        z = a + frac[:, None] * (bs[run] - a)
        d = self.vae.decode(z)
        seg = segment_lengths(d, g.spheres)
        out = np.add.reduceat(seg, starts)  # each run's sum; the joints between runs excluded:
        joints = np.cumsum(counts)[:-1] - 1
        out[:-1] -= seg[joints]
        if g.keep_out is not None:
            bad = g.inside_keep_out(d.mu, CUT_FACTOR)  # the margin the graph's cut keeps
            out[np.add.reduceat(bad.astype(int), starts) > 0] = np.inf
        return out

    def _smooth(
        self, points: np.ndarray, seg: np.ndarray, graph_length: float, sign: int, notes
    ) -> Geodesic:
        """A monotone cubic (PCHIP) through the latent points and their segments' midpoints, on
        cumulative Riemannian length, decoded; the polyline instead if the curve enters a hard
        obstacle's keep-out. (Measured on 10 random grasp pairs: a natural cubic spline through
        the node path was within 5% of the spline-energy length on 5, this on 9.)"""
        if len(points) == 1:
            points, seg = np.repeat(points, 2, axis=0), np.zeros(1)
        t = np.r_[0.0, np.cumsum(np.maximum(seg, 1e-12))]
        if len(points) > 2:  # the midpoints too, so that the curve hugs the straight segments
            mids = 0.5 * (points[:-1] + points[1:])
            points = np.vstack([np.stack([points[:-1], mids], 1).reshape(-1, points.shape[1]),
                                points[-1:]])  # fmt: skip
            t = np.r_[np.stack([t[:-1], 0.5 * (t[:-1] + t[1:])], 1).ravel(), t[-1]]
        u = np.linspace(0.0, t[-1], self.samples)
        for latent in _interpolations(t, points, u):
            d = self.vae.decode(latent)
            if not self._g.violates_keep_out(d.mu):
                break
        else:
            notes = (*notes, "the smoothed path enters an obstacle's keep-out distance")
        q = d.m.copy()
        flips = np.cumprod(np.r_[1.0, np.sign(np.sum(q[1:] * q[:-1], axis=1) + 1e-300)])
        q *= flips[:, None]  # a continuous sign along the path (q and -q are one orientation)
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(d.mu, axis=0), axis=1))]
        return Geodesic(
            position=d.mu, orientation=q, latent=latent, arc_length=arc,
            length=float(segment_lengths(d, self._g.spheres).sum()),
            graph_length=float(graph_length), goal_sign=sign, warnings=notes,
        )  # fmt: skip

    # ---- input --------------------------------------------------------------------------------

    def _check_pose(self, pose: np.ndarray, name: str) -> tuple[np.ndarray, str]:
        P, Q = self.vae.position_dim, self.vae.orientation_dim
        p = np.asarray(pose, dtype=float).ravel()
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

    def _off_manifold(self, pose: np.ndarray, name: str) -> list[str]:
        """A warning if the pose's reconstruction through the model is poor."""
        P = self.vae.position_dim
        x, q = pose[:P], pose[P:]
        d = self.vae.decode(self.vae.encode(x, q))
        err_m = float(np.linalg.norm(d.mu[0] - x))
        c = min(1.0, abs(float(d.m[0] @ q)))
        err_deg = math.degrees((2.0 if len(q) == 4 else 1.0) * math.acos(c))
        if err_m > self.off_manifold_m or err_deg > self.off_manifold_deg:
            return [
                f"{name}: off the learned manifold (reconstruction error {1e3 * err_m:.0f} mm, "
                f"{err_deg:.1f} deg); the geodesic starts from its nearest learned pose"
            ]
        return []


def _interpolations(t: np.ndarray, points: np.ndarray, u: np.ndarray):
    """Latent curves through `points` at parameters t, sampled at u: a monotone cubic (PCHIP:
    C1, and between two points it stays in their box, so it does not overshoot out of a valley
    as a natural cubic spline through a zig-zag does), then the polyline."""
    if len(points) > 2:
        yield PchipInterpolator(t, points)(u)
    yield np.stack([np.interp(u, t, points[:, k]) for k in range(points.shape[1])], axis=1)
