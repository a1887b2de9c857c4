"""Geodesic queries on the cached latent graph (paper Sec. IV-C, DESIGN.md section 4).

Start and goal poses are encoded (encoder mean; both signs of the goal quaternion are tried in one
search that stops at the nearer of the two codes, so the shorter geodesic is kept), the graph is
searched between their nearest nodes, and the node path is smoothed by a cubic spline through the
latent points, parametrised by cumulative Riemannian length, sampled and decoded into positions and
unit quaternions (w first). Run time uses numpy, scipy and the compiled search only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from planner.ambient import Sphere
from planner.curve_length import segment_lengths
from planner.graph_search import astar
from planner.latent_graph import LatentGraph
from planner.numpy_vae import NumpyVAE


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
    ) -> None:
        if samples < 2:
            raise ValueError(f"samples must be at least 2 (got {samples})")
        self.vae, self.graph, self.samples = vae, graph, int(samples)
        self.off_manifold_m, self.off_manifold_deg = off_manifold_m, off_manifold_deg

    def set_obstacles(
        self, spheres: Sequence[Sphere], hard: bool = False, clearance: float = 0.0
    ) -> int:
        """The obstacles of the following queries (planner.latent_graph.LatentGraph)."""
        return self.graph.set_obstacles(spheres, hard, clearance)

    # ---- queries ------------------------------------------------------------------------------

    def plan(self, start: np.ndarray, goal: np.ndarray, via: Sequence[np.ndarray] = ()) -> Geodesic:
        """Geodesic from start to goal pose (P + Q values each: position, then unit quaternion
        w first), through the via poses in order."""
        poses = [self._check_pose(p, name) for p, name in
                 [(start, "start"), *((v, f"via {i}") for i, v in enumerate(via)),
                  (goal, "goal")]]  # fmt: skip
        notes = [w for p, name in poses for w in self._off_manifold(p, name)]
        P = self.vae.position_dim
        z = self.vae.encode(poses[0][0][:P], poses[0][0][P:])[0]
        points, graph_length, sign = [z], 0.0, 1
        for k, (pose, _) in enumerate(poses[1:], start=1):
            x, q = pose[:P], pose[P:]
            codes = np.concatenate([self.vae.encode(x, q), self.vae.encode(x, -q)])
            path, length, reached = self._search(points[-1], codes)
            if not np.isfinite(length):
                raise PlanningError(f"{poses[k][1]}: not reachable on the graph (obstacles?)")
            sign = 1 if reached == 0 else -1
            points.extend(self.graph.nodes[path[1:-1]])
            points.append(codes[reached])
            graph_length += length
        return self._smooth(np.array(points), graph_length, sign, tuple(notes))

    def _search(self, z0: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, float, int]:
        """(node path, length, index of the goal reached) from the node nearest z0 to the nearer
        of the nodes nearest `goals` (the goal's two codes, one per sign: one search finds the
        shorter)."""
        g = self.graph
        s = g.nearest_node(z0)
        targets = np.array([g.nearest_node(z) for z in goals], dtype=np.int64)
        if s in targets:
            return np.array([s, s]), 0.0, int(np.flatnonzero(targets == s)[0])
        path, length = astar(g.indptr, g.indices, g.weights, g.nodes, g.rho, s, targets)
        reached = int(np.flatnonzero(targets == path[-1])[0]) if len(path) else 0
        return path, length, reached

    def _smooth(self, points: np.ndarray, graph_length: float, sign: int, notes) -> Geodesic:
        """Cubic spline through the latent points on cumulative Riemannian length; decoded."""
        keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-12]
        points = points[keep]
        spheres = self.graph.spheres
        if len(points) == 1:
            points = np.repeat(points, 2, axis=0)
        seg = segment_lengths(self.vae.decode(points), spheres)
        t = np.r_[0.0, np.cumsum(np.maximum(seg, 1e-12))]
        u = np.linspace(0.0, t[-1], self.samples)
        for latent in _interpolations(t, points, u):
            d = self.vae.decode(latent)
            if not self.graph.violates_keep_out(d.mu):
                break
        else:
            notes = (*notes, "the smoothed path enters an obstacle's keep-out distance")
        q = d.m.copy()
        flips = np.cumprod(np.r_[1.0, np.sign(np.sum(q[1:] * q[:-1], axis=1) + 1e-300)])
        q *= flips[:, None]  # a continuous sign along the path (q and -q are one orientation)
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(d.mu, axis=0), axis=1))]
        return Geodesic(
            position=d.mu, orientation=q, latent=latent, arc_length=arc,
            length=float(segment_lengths(d, spheres).sum()), graph_length=float(graph_length),
            goal_sign=sign, warnings=notes,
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
    """Latent curves through `points` at parameters t, sampled at u, smoothest first: a natural
    cubic spline (C2, may overshoot between the points), a monotone cubic (PCHIP: C1, stays
    within each pair of neighbours' box), the polyline. Hard obstacles take the first that keeps
    out of them."""
    if len(points) > 2:
        yield CubicSpline(t, points, bc_type="natural")(u)
        yield PchipInterpolator(t, points)(u)
    yield np.stack([np.interp(u, t, points[:, k]) for k in range(points.shape[1])], axis=1)
