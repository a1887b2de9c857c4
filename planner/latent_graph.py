"""The cached latent graph of paper Sec. IV-C (docs/design.md section 4).

A G x G grid over the latent box of the model's RBF centres (the k-means centres of the encoded
training data) in one half-plane (half = +1: z1 > 0, -1: z1 < 0) plus a margin, 8-connected. The
encoder puts q and -q of every pose in the two half-planes (model.vae), and either code is the
same pose, so a graph need only span one: spanning both would halve the grid's resolution. The
two halves decode differently, though, so GeodesicPlanner can search a graph of each. Every node
and every edge midpoint is decoded once, at build time, and so is a grid FINE times as dense,
which LatentGraph.interpolate interpolates bicubically: the planner's decoder at run time
(planner.geodesic), 30-40 times faster than the model's for the same points. The obstacle-free
distances from a few landmark nodes are kept for the search's heuristic (planner.graph_search).
An edge's weight is its length in the embedding, split in a position part and an orientation
part so that obstacles rescale only the first:

    pos = |d mu|^2 + |d sigma|^2,   ori = |d m|^2 + |d s|^2,   w = sqrt(a(mu_mid) pos + ori),

with a the ambient factor of the obstacles (planner.ambient) at the decoded edge midpoint. The
obstacle-free weights are kept; setting obstacles recomputes only the edges whose midpoints lie
within an obstacle's influence radius (compiled passes over the midpoints, planner.reweight),
and resets the edges the previous obstacles had changed, so removing every obstacle restores the
weights bit for bit.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from geometry.spheres import Spheres
from planner.ambient import check_spheres, etas, influence_radius, sphere_arrays
from planner.curve_length import embedding_parts, pair_lengths
from planner.curve_refine import refine_curve
from planner.decoded_field import decode_on_field, greedy_shortcut, straight_lengths
from planner.graph_search import landmark_distances, reachable
from planner.numpy_vae import Decoded, NumpyVAE
from planner.reweight import cut_edges, hard_cut, restore_edges, reweight_edges, uncut_edges

OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1))  # each undirected 8-neighbour edge once
# hard mode cuts at radius + CUT_FACTOR x clearance: the decoded curve between two kept nodes
# comes up to ~5 mm closer than they do (measured on the grasp graph, 1-2 cm node spacing), and
# the smoothed path is checked against radius + clearance. (At 2.0 a goal 6.7 cm from a 5 cm
# sphere was cut off the graph although the 1 cm clearance leaves it reachable.)
CUT_FACTOR = 1.5
LANDMARKS = 8  # of the A* heuristic (planner.graph_search)
# the interpolation grid (LatentGraph.interpolate): this many steps per node spacing. Measured
# on 2,000 points about the pour data (within a node spacing of it) at FINE = 2: positions within
# 0.10 mm of the decoder's, orientations within 0.01 degrees, sigma within 2.5% (median; 17% at
# the 99th percentile, where sigma climbs off the data); bilinear instead of bicubic: 1.0 mm, and
# sigma 6.7% (median)
FINE = 2
DECODE_CHUNK = 4096  # decoder batch while building it (the RBF distances: B x 500 values)


def check_obstacles(spheres: Spheres, eta: np.ndarray, clearance: float,
                    position_dim: int) -> None:  # fmt: skip
    """ValueError (one line) for a negative or non-finite clearance, or spheres the metric
    cannot take (planner.ambient.check_spheres)."""
    if not (clearance >= 0 and np.isfinite(clearance)):
        raise ValueError(f"clearance must be non-negative (got {clearance})")
    check_spheres(spheres, eta, position_dim)


class LatentGraph:
    """Nodes, edges, weights (CSR, both directions) and the obstacle re-weighting."""

    def __init__(
        self, vae: NumpyVAE, size: int = 100, margin: float = 0.1, half: int = 1,
        fine: int = FINE,
    ) -> None:  # fmt: skip
        if size < 2:
            raise ValueError(f"grid size must be at least 2 (got {size})")
        if fine < 1:
            raise ValueError(f"fine must be at least 1 (got {fine})")
        t0 = time.perf_counter()
        self.vae, self.size = vae, int(size)
        self.half = 1 if half >= 0 else -1
        mine = vae.centres[self.half * vae.centres[:, 0] > 0]  # +1: the cluster of q . q_ref > 0
        mine = mine if len(mine) else vae.centres
        lo, hi = mine.min(0), mine.max(0)
        pad = margin * (hi - lo)
        self.lo, self.hi = lo - pad, hi + pad
        axes = [np.linspace(self.lo[k], self.hi[k], self.size) for k in range(2)]
        g0, g1 = np.meshgrid(*axes, indexing="ij")  # node (i, j) -> index i * size + j
        self.nodes = np.stack([g0.ravel(), g1.ravel()], axis=1)
        self.spacing = float(np.min((self.hi - self.lo) / (self.size - 1)))  # grid step
        self.decoded: Decoded = vae.decode(self.nodes)
        self._build_field(int(fine))
        d = self.decoded
        self.edges = _grid_edges(self.size)
        self._edge_ends = (self.edges[:, 0].copy(), self.edges[:, 1].copy())  # contiguous
        a, b = self.edges[:, 0], self.edges[:, 1]
        self.pos_part, self.ori_part = embedding_parts(d.take(a), d.take(b))
        self.midpoints = vae.decode_position(0.5 * (self.nodes[a] + self.nodes[b]))
        # sqrt(pos + ori), by the kernel the queries use: loaded (or compiled) now, not then
        self.base_weights = pair_lengths(d.take(a), d.take(b))
        self._build_csr()
        self._node_t = np.ascontiguousarray(d.mu.T)  # (P, n), for the hard mode's cut
        self._node_scratch = (np.empty(len(self.nodes), dtype=bool), np.empty(len(self.nodes)))
        self._mid_cut = np.zeros(len(self.edges), dtype=bool)  # midpoints in the cut's reach
        self._changed = np.zeros(len(self.edges), dtype=bool)  # weight differs from the base one
        self._mid_t = np.ascontiguousarray(self.midpoints.T)  # (P, E), for planner.reweight
        E = len(self.edges)  # planner.reweight's scratch: (K, E) rows per obstacle, (E,) sums
        self._scratch = (np.empty((0, E)), np.empty((0, E), dtype=bool), np.empty(E),
                         np.empty(E, dtype=bool))  # fmt: skip
        self._cut: np.ndarray | None = None  # edges cut by the hard mode (weight inf)
        self._cut_weights = np.empty(0)  # and the weights the obstacles' metric gave them
        self.spheres = Spheres.empty(self.vae.position_dim)  # the obstacles
        self.eta = np.zeros(0)  # and their cost scales
        self.keep_out: float | None = None  # hard mode: the clearance kept beyond each radius
        # obstacles only lengthen edges: obstacle-free distances bound the search from below
        self.landmarks = landmark_distances(self.indptr, self.indices, self.weights, LANDMARKS)
        # load (or compile) the re-weighting and cutting kernels now; clearing restores the
        # obstacle-free weights bit for bit
        tiny = Spheres.at_rest(d.mu[0], 1e-6)
        self.set_obstacles(tiny, 1.0, hard=True)
        self.connects(np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.int64))
        self.set_obstacles(tiny, 1.0)  # the soft fallback's restore
        self.set_obstacles(tiny, 1.0, hard=True)
        self.set_obstacles()
        self.interpolate(self.nodes[:1])  # and the field's kernels
        self.straight_lengths(self.nodes[:1], self.nodes[1:2])
        self.shortcut(self.nodes[:3], np.ones(2), (2,), 1.0)
        self.refine(self.nodes[[0, 1, 2]], 1, 1)
        self.build_time_s = time.perf_counter() - t0

    def _build_field(self, fine: int) -> None:
        """The decodings on a grid `fine` times as dense as the nodes' (the nodes' own reused),
        stacked (mu, log sigma, m, log s) per point, for LatentGraph.interpolate."""
        m = fine * (self.size - 1) + 1
        axes = [np.linspace(self.lo[k], self.hi[k], m) for k in range(2)]
        g0, g1 = np.meshgrid(*axes, indexing="ij")
        z = np.stack([g0.ravel(), g1.ravel()], axis=1)
        at_node = (np.arange(m) % fine == 0)[:, None] & (np.arange(m) % fine == 0)[None]
        self._field = np.empty((m * m, 2 * self.vae.position_dim + self.vae.orientation_dim + 1))
        self._field[at_node.ravel()] = _stacked(self.decoded)
        rest = np.flatnonzero(~at_node.ravel())
        for k in range(0, len(rest), DECODE_CHUNK):
            rows = rest[k : k + DECODE_CHUNK]
            self._field[rows] = _stacked(self.vae.decode(z[rows]))
        self._fine_size = m
        self._field_scale = (m - 1) / (self.hi - self.lo)  # latent -> fine grid coordinates

    def _build_csr(self) -> None:
        n, E = len(self.nodes), len(self.edges)
        rows = np.concatenate([self.edges[:, 0], self.edges[:, 1]])
        cols = np.concatenate([self.edges[:, 1], self.edges[:, 0]])
        edge_of = np.concatenate([np.arange(E), np.arange(E)])
        order = np.lexsort((cols, rows))
        self.indices = cols[order].astype(np.int64)
        self.indptr = np.searchsorted(rows[order], np.arange(n + 1)).astype(np.int64)
        slot_edge = edge_of[order]
        # the two CSR entries of each edge: the positions of e in slot_edge, in order
        self.slots = np.argsort(slot_edge, kind="stable").reshape(E, 2).astype(np.int64)
        self.weights = self.base_weights[slot_edge].copy()

    # ---- obstacles ----------------------------------------------------------------------------

    def set_obstacles(
        self,
        spheres: Spheres | None = None,
        eta: float | np.ndarray = 0.0,
        hard: bool = False,
        clearance: float = 0.0,
    ) -> int:
        """Make `spheres` the obstacles (replacing the previous ones; None: none), each with its
        cost scale `eta` (one for all, or one each); returns the number of edges written.
        hard: paths must keep `clearance` (metres) beyond each radius; the graph is cut at every
        edge whose end nodes or midpoint decode to within the radius plus
        CUT_FACTOR x clearance of a centre, so that the smooth curve between them keeps it too
        (GeodesicPlanner checks)."""
        if spheres is None:
            spheres = Spheres.empty(self.vae.position_dim)
        eta = etas(spheres, eta)
        check_obstacles(spheres, eta, clearance, self.vae.position_dim)
        if (not hard and self._cut is not None and spheres.same_as(self.spheres)
                and np.array_equal(eta, self.eta)):  # fmt: skip
            # the same spheres, soft (a re-plan the hard mode walled off): the cut edges get
            # back the weights the metric gave them, bit for bit those of a full re-weighting
            uncut_edges(self.weights, self.slots, self._cut, self._cut_weights)
            written, self._cut, self.keep_out = len(self._cut), None, None
            return written
        radius = spheres.radius.tolist()
        centres, scale, eta_k = sphere_arrays(spheres, eta, self.vae.position_dim)
        reach2 = np.array([r**2 for r in influence_radius(spheres, eta)], dtype=float)
        if self._cut is not None:  # the previous call's hard cuts: restore those edges first
            restore_edges(self.weights, self.slots, self._cut, self.base_weights, self._changed)
            self._cut = None
        if len(spheres) > len(self._scratch[0]):  # kept: fresh (K, E) arrays cost page faults
            self._scratch = (np.empty((len(spheres), len(self.edges))),
                             np.empty((len(spheres), len(self.edges)), dtype=bool),
                             *self._scratch[2:])  # fmt: skip
        cut2 = np.array([(r + CUT_FACTOR * clearance) ** 2 if hard else -1.0
                         for r in radius])  # fmt: skip
        written = reweight_edges(
            self._mid_t, self.pos_part, self.ori_part, self.base_weights, self.slots,
            self.weights, centres, scale, eta_k, reach2, self._changed, self._scratch,
            cut2, self._mid_cut,
        )  # fmt: skip
        if hard and len(spheres):
            cut = hard_cut(self._node_t, *self._edge_ends, centres, cut2, self._mid_cut,
                           *self._node_scratch)  # fmt: skip
            self._cut_weights = cut_edges(self.weights, self.slots, cut)  # their soft weights
            self._cut = cut
            written += len(cut)
        self.spheres, self.eta = spheres, eta
        self.keep_out = float(clearance) if hard else None
        return int(written)

    def connects(self, sources: np.ndarray, targets: np.ndarray) -> bool:
        """Whether a path of finite edges joins some node of `sources` to some node of `targets`
        (always, outside the hard mode: every edge is finite and the graph connected). A search
        between nodes the cut has walled off from each other cannot succeed, and would settle
        every node it can reach before it gives up (6-8 ms on the pour graph)."""
        if self._cut is None:
            return True
        return bool(reachable(self.indptr, self.indices, self.weights, sources, targets))

    def own_pages(self) -> None:
        """Write every page of the arrays that re-weighting writes, unchanged: in a forked
        process the copy-on-write faults then come now, not during the first re-plans."""
        for a in (self.weights, self._changed, self._mid_cut, *self._scratch, *self._node_scratch):
            a[...] = a

    def inside_keep_out(self, positions: np.ndarray, factor: float = 1.0) -> np.ndarray:
        """(B,) whether each of `positions` (B, P) lies within a hard obstacle's radius plus
        `factor` x the clearance (all False outside the hard mode)."""
        inside = np.zeros(len(positions), dtype=bool)
        if self.keep_out is not None:
            for c, r in zip(self.spheres.position, self.spheres.radius.tolist(), strict=True):
                reach = r + factor * self.keep_out
                inside |= ((positions - c) ** 2).sum(1) < reach**2
        return inside

    def violates_keep_out(self, positions: np.ndarray) -> bool:
        """Whether any of `positions` lies within a hard obstacle's keep-out."""
        return bool(self.inside_keep_out(positions).any())

    # ---- lookup -------------------------------------------------------------------------------

    def block_around(self, z: np.ndarray) -> np.ndarray:
        """The nodes of the 3 x 3 block centred on the node nearest latent point z."""
        i0, j0 = divmod(self.nearest_node(z), self.size)
        i = np.arange(max(i0 - 1, 0), min(i0 + 2, self.size))
        j = np.arange(max(j0 - 1, 0), min(j0 + 2, self.size))
        return (i[:, None] * self.size + j[None]).ravel().astype(np.int64)

    def interpolate(self, z: np.ndarray) -> Decoded:
        """The decodings at latent points z (B, 2), clamped into the box, interpolated
        bicubically on the fine grid (LatentGraph's `fine`; planner.decoded_field)."""
        P, Q = self.vae.position_dim, self.vae.orientation_dim
        z = np.asarray(z, dtype=float).reshape(-1, 2)
        v = decode_on_field(self._field, self._fine_size, self.lo, self._field_scale, z, P, Q)
        return Decoded(mu=v[:, :P], sigma=v[:, P : 2 * P], m=v[:, 2 * P : 2 * P + Q], s=v[:, -1])

    def _field_args(self) -> tuple:
        return (self._field, self._fine_size, self.lo, self._field_scale, self.vae.position_dim,
                self.vae.orientation_dim)  # fmt: skip

    def _metric_args(self, factor: float = CUT_FACTOR) -> tuple:
        """(centres, -1 / (2 w^2) (w the bump's width: planner.ambient), eta, squared keep-out
        radii or none) of the obstacles; the keep-out reaches radius + factor x clearance."""
        centres, sq, eta = sphere_arrays(self.spheres, self.eta, self.vae.position_dim)
        reach2 = np.empty(0)
        if self.keep_out is not None:
            radius = self.spheres.radius.tolist()
            reach2 = np.array([r + factor * self.keep_out for r in radius]) ** 2
        return centres, sq, eta, reach2

    def straight_lengths(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(S,) Riemannian lengths, with the obstacles' metric, of the straight latent segments
        from each row of a (S, 2) to the same row of b, both in the box: sampled at about the
        node spacing and decoded on the field (interpolate), in one compiled pass; inf where a
        sample comes within a hard obstacle's radius plus CUT_FACTOR x its clearance."""
        a, b = (np.ascontiguousarray(x, dtype=float).reshape(-1, 2) for x in (a, b))
        return straight_lengths(*self._field_args(), a, b, self.spacing, *self._metric_args())

    def shortcut(
        self, points: np.ndarray, step: np.ndarray, runs: Sequence[int], no_longer: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """decoded_field.greedy_shortcut on the latent points (n, 2) in the box, step (n - 1,)
        the lengths between them, with the obstacles' metric and keep-out."""
        return greedy_shortcut(*self._field_args(), np.ascontiguousarray(points, dtype=float),
                               np.ascontiguousarray(step, dtype=float),
                               np.asarray(runs, dtype=np.int64), float(no_longer), self.spacing,
                               *self._metric_args())  # fmt: skip

    @property
    def field_step(self) -> float:
        """The smaller latent step of the interpolation grid (LatentGraph.interpolate)."""
        return float(np.min(1.0 / self._field_scale))

    def refine(
        self, points: np.ndarray, sub: int, iterations: int, tolerance: float = 1e-4
    ) -> np.ndarray:
        """planner.curve_refine.refine_curve on the latent polyline points (N, 2) in the box,
        sampled `sub` times per segment, with the obstacles' metric; a hard obstacle's keep-out
        (radius plus clearance, as violates_keep_out) is not entered. The refined points."""
        z, _, _, _ = refine_curve(*self._field_args(), np.ascontiguousarray(points, dtype=float),
                                  int(sub), self.lo, self.hi, *self._metric_args(1.0),
                                  int(iterations), float(tolerance))  # fmt: skip
        return z

    def inside(self, z: np.ndarray) -> np.ndarray:
        """(B,) whether each latent point of z (B, 2) lies in the graph's box."""
        return np.all((z >= self.lo) & (z <= self.hi), axis=1)

    def nearest_node(self, z: np.ndarray) -> int:
        """Index of the grid node nearest to latent point z (clipped into the box)."""
        step = (self.hi - self.lo) / (self.size - 1)
        ij = np.clip(np.rint((np.asarray(z, dtype=float) - self.lo) / step), 0, self.size - 1)
        return int(ij[0]) * self.size + int(ij[1])


def _stacked(d: Decoded) -> np.ndarray:
    """(B, 2P + Q + 1) the decoder outputs side by side: mu, log sigma, m, log s."""
    return np.hstack([d.mu, np.log(d.sigma), d.m, np.log(d.s)[:, None]])


def _grid_edges(size: int) -> np.ndarray:
    """(E, 2) node index pairs of the 8-connected size x size grid, each edge once."""
    i, j = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    pairs = []
    for di, dj in OFFSETS:
        i2, j2 = i + di, j + dj
        ok = (i2 >= 0) & (i2 < size) & (j2 >= 0) & (j2 < size)
        pairs.append(np.stack([(i * size + j)[ok], (i2 * size + j2)[ok]], axis=1))
    return np.concatenate(pairs).astype(np.int64)
