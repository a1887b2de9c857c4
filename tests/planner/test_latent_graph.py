"""The latent graph: its weights are the induced metric's lengths, its search is Dijkstra's, and
obstacles re-weight only nearby edges and leave no trace once removed."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
import torch
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from model.metric import induced_metric
from planner.ambient import ambient_factor
from planner.graph_search import node_to_nodes
from planner.latent_graph import CUT_FACTOR, LatentGraph
from tests.planner.metric_spheres import metric


def _csr(g: LatentGraph) -> sp.csr_matrix:
    n = len(g.nodes)
    return sp.csr_matrix((g.weights.copy(), g.indices, g.indptr), shape=(n, n))


def test_grid_is_8_connected_and_symmetric(pour_graph):
    g = pour_graph
    G = g.size
    assert len(g.nodes) == G * G
    assert len(g.edges) == 2 * G * (G - 1) + 2 * (G - 1) ** 2
    degree = np.diff(g.indptr)
    assert degree.max() == 8 and degree.min() == 3  # corners
    A = _csr(g)
    assert (A != A.T).nnz == 0
    print(f"\n100 x 100 graph built in {g.build_time_s:.2f} s, {len(g.edges)} edges")


def _torch_chords(model, za: np.ndarray, zb: np.ndarray, spheres=()) -> np.ndarray:
    """Embedding distance between the torch model's decodings at za and zb (float64), with the
    ambient factor at the decoded latent midpoint on the position part (as the graph has it)."""
    with torch.no_grad():
        mu_a, sig_a, m_a, k_a = model.decode(torch.as_tensor(za, dtype=torch.float64))
        mu_b, sig_b, m_b, k_b = model.decode(torch.as_tensor(zb, dtype=torch.float64))
        mid = model.decode(torch.as_tensor(0.5 * (za + zb), dtype=torch.float64))[0].numpy()
    pos = ((mu_b - mu_a) ** 2).sum(-1) + ((sig_b - sig_a) ** 2).sum(-1)
    ori = ((m_b - m_a) ** 2).sum(-1) + (torch.rsqrt(k_b) - torch.rsqrt(k_a)) ** 2
    a = ambient_factor(mid, *metric(*spheres)) if spheres else 1.0
    return np.sqrt(a * pos.numpy() + ori.numpy())


def test_edge_weights_are_metric_lengths(pour_graph, pour_model):
    """Each edge weight is the embedding distance between the torch model's decodings at its
    nodes (with and without an obstacle), and that distance is the induced metric's length
    dz^T M dz to first order (checked on short steps: one grid edge can be longer than the
    narrow valleys, where the first-order length is no guide)."""
    g = pour_graph
    rng = np.random.default_rng(0)
    centres = g.vae.centres[rng.choice(len(g.vae.centres), 100, replace=False)]
    centres = centres[centres[:, 0] > 0]
    e = np.array([np.flatnonzero(np.all(g.edges[:, :1] == g.nearest_node(c), axis=1))[0]
                  for c in centres])  # fmt: skip
    a, b = g.edges[e, 0], g.edges[e, 1]
    model = pour_model.double()
    try:
        chords = _torch_chords(model, g.nodes[a], g.nodes[b])
        sphere = (g.midpoints[e[0]], 0.05, 20.0)
        chords_o = _torch_chords(model, g.nodes[a], g.nodes[b], [sphere])
        dz = (
            1e-4
            * (g.nodes[b] - g.nodes[a])
            / np.linalg.norm(g.nodes[b] - g.nodes[a], axis=1)[:, None]
        )
        short = _torch_chords(model, g.nodes[a], g.nodes[a] + dz)
        z_mid = torch.as_tensor(g.nodes[a] + 0.5 * dz, dtype=torch.float64)
        M = induced_metric(model, z_mid).detach().numpy()
    finally:
        pour_model.float()
    np.testing.assert_allclose(g.base_weights[e], chords, rtol=1e-6)
    g.set_obstacles(*metric(sphere))
    np.testing.assert_allclose(g.weights[g.slots[e, 0]], chords_o, rtol=1e-6)
    g.set_obstacles()
    w_metric = np.sqrt(np.einsum("bi,bij,bj->b", dz, M, dz))
    rel = np.abs(short - w_metric) / w_metric
    print(f"\nshort steps: embedding distance vs metric length, median {np.median(rel):.1e}, "
          f"max {rel.max():.1e}")  # fmt: skip
    assert np.median(rel) < 1e-3 and np.percentile(rel, 90) < 1e-2


@pytest.mark.parametrize("obstacles", [0, 3])
def test_search_finds_dijkstras_length(pour_graph, obstacles):
    """Also with obstacles: the landmarks' bound comes from the obstacle-free weights."""
    g = pour_graph
    rng = np.random.default_rng(1)
    g.set_obstacles(*metric(*[(g.midpoints[k], 0.05, 20.0)
                              for k in rng.choice(len(g.edges), obstacles)]))  # fmt: skip
    A = _csr(g)
    try:
        for _ in range(10):
            s, t = rng.choice(len(g.nodes), 2, replace=False)
            path, length = node_to_nodes(g, s, [t])
            ref = dijkstra(A, indices=s)[t]
            assert np.isclose(length, ref, rtol=1e-12), (length, ref)
            assert path[0] == s and path[-1] == t
            steps = [A[u, v] for u, v in itertools.pairwise(path)]
            assert all(w > 0 for w in steps) and np.isclose(sum(steps), length, rtol=1e-12)
    finally:
        g.set_obstacles()


def test_interpolation_is_exact_on_the_grid_and_close_between(pour_graph):
    """LatentGraph.interpolate, the planner's run-time decoder: the node decodings at the
    nodes; between them within 0.5 mm and 0.1 degrees of the model's decoder, sigma within 5%
    (median) and 40% (measured: 0.10 mm, 0.01 degrees, 2.5% and 25%)."""
    g = pour_graph
    inner = np.flatnonzero((np.arange(len(g.nodes)) % g.size < g.size - 1)
                           & (np.arange(len(g.nodes)) < g.size * (g.size - 1)))  # fmt: skip
    k = np.random.default_rng(3).choice(inner, 50, replace=False)
    at = g.interpolate(g.nodes[k])
    for field in ("mu", "sigma", "m", "s"):
        np.testing.assert_allclose(getattr(at, field), getattr(g.decoded, field)[k], atol=1e-12)
    z = g.nodes[k] + 0.37 * g.spacing
    at, ref = g.interpolate(z), g.vae.decode(z)
    assert np.linalg.norm(at.mu - ref.mu, axis=1).max() < 5e-4
    assert np.degrees(2 * np.arccos(np.abs(np.sum(at.m * ref.m, axis=1)).clip(0, 1))).max() < 0.1
    assert np.median(np.abs(at.sigma / ref.sigma - 1)) < 0.05
    assert np.abs(at.sigma / ref.sigma - 1).max() < 0.4  # measured 0.25 here (off the data)


def test_two_goals_stop_at_the_nearer(pour_graph):
    g = pour_graph
    rng = np.random.default_rng(4)
    for _ in range(5):
        s, t1, t2 = (int(v) for v in rng.choice(len(g.nodes), 3, replace=False))
        one = [node_to_nodes(g, s, [t])
               for t in (t1, t2)]  # fmt: skip
        path, length = node_to_nodes(g, s, [t1, t2])
        best = min(one, key=lambda r: r[1])
        assert np.isclose(length, best[1], rtol=1e-12) and path[-1] == best[0][-1]


def test_obstacles_reweight_only_nearby_edges_and_removal_restores(pour_graph):
    g = pour_graph
    before = g.weights.copy()
    rng = np.random.default_rng(2)
    spheres = [(g.midpoints[k], 0.05, 30.0) for k in rng.choice(len(g.edges), 4)]
    for count in (1, 2, 4):
        g.set_obstacles(*metric(*spheres[:count]))
        # every edge has exactly the weight of a full recomputation (to the influence cut-off)
        a = ambient_factor(g.midpoints, *metric(*spheres[:count]))
        full = np.sqrt(a * g.pos_part + g.ori_part)
        w = g.weights[g.slots[:, 0]]
        assert np.array_equal(g.weights[g.slots[:, 0]], g.weights[g.slots[:, 1]])
        assert np.allclose(w, full, rtol=1e-8, atol=0)
        assert np.all(w >= g.base_weights)
    moved = [(np.asarray(c) + 0.02, r, e) for c, r, e in spheres]
    g.set_obstacles(*metric(*moved))
    a = ambient_factor(g.midpoints, *metric(*moved))
    assert np.allclose(g.weights[g.slots[:, 0]], np.sqrt(a * g.pos_part + g.ori_part), rtol=1e-8)
    g.set_obstacles()
    assert np.array_equal(g.weights, before)  # bit for bit


@pytest.mark.parametrize("clearance", [0.0, 0.01])
@pytest.mark.parametrize("count", [1, 2])
def test_hard_mode_cuts_the_nodes_inside(pour_graph, clearance, count):
    """Every edge with an end node or its midpoint within a sphere's radius plus CUT_FACTOR x
    the clearance is cut, no other; spheres of different radii each with their own reach."""
    g = pour_graph
    k = g.nearest_node(g.vae.centres[0])
    spheres = [
        (g.decoded.mu[k], 0.03, 10.0),
        (g.decoded.mu[g.nearest_node(g.vae.centres[-1])], 0.05, 10.0),
    ]
    spheres = spheres[:count]
    g.set_obstacles(*metric(*spheres), hard=True, clearance=clearance)
    inside = np.zeros(len(g.nodes), dtype=bool)
    mid_inside = np.zeros(len(g.edges), dtype=bool)
    for centre, radius, _ in spheres:
        reach = radius + CUT_FACTOR * clearance
        inside |= np.linalg.norm(g.decoded.mu - centre, axis=1) <= reach
        mid_inside |= np.linalg.norm(g.midpoints - centre, axis=1) <= reach
    touching = np.isin(g.edges, np.flatnonzero(inside)).any(axis=1) | mid_inside
    assert g.violates_keep_out(g.decoded.mu[k][None])  # the centre is kept out of
    assert inside[k] and np.all(np.isinf(g.weights[g.slots[touching]]))
    assert np.all(np.isfinite(g.weights[g.slots[~touching]]))
    other = int(np.flatnonzero(~inside)[0])
    path, _ = node_to_nodes(g, other, [k])
    assert len(path) == 0  # the node inside cannot be reached
    g.set_obstacles(*metric(*spheres))  # the same spheres soft: nothing cut, the metric's
    a = ambient_factor(g.midpoints, *metric(*spheres))
    assert np.allclose(g.weights[g.slots[:, 0]], np.sqrt(a * g.pos_part + g.ori_part), rtol=1e-8)
    g.set_obstacles()
    assert np.all(np.isfinite(g.weights))


def test_soft_after_hard_restores_the_metric_weights_bit_for_bit(pour_graph):
    """The hard mode's fallback (the same spheres, soft) gives the cut edges back their
    weights without a re-weighting: the weights of a fresh soft call, bit for bit."""
    g = pour_graph
    k = g.nearest_node(g.vae.centres[0])
    spheres = metric((g.decoded.mu[k], 0.04, 20.0))
    g.set_obstacles(*spheres)
    soft = g.weights.copy()
    g.set_obstacles()
    g.set_obstacles(*spheres, hard=True, clearance=0.01)
    assert np.isinf(g.weights).any()
    assert g.set_obstacles(*spheres) < len(g.edges) // 10  # only the cut edges written
    assert np.array_equal(g.weights, soft) and g.keep_out is None
    moved = metric((g.decoded.mu[k] + 0.01, 0.04, 20.0))
    g.set_obstacles(*moved, hard=True, clearance=0.01)  # other spheres: a full re-weighting
    g.set_obstacles(*moved)
    fresh = g.weights.copy()
    g.set_obstacles()
    g.set_obstacles(*moved)
    assert np.array_equal(g.weights, fresh)
    g.set_obstacles()


def test_connects_is_scipys_connected_components(pour_graph):
    """Whether the hard mode's cut walls two sets of nodes off from each other, as scipy's
    connected_components of the finite edges says, for blocks of nodes anywhere; a sphere
    across the data splits the graph, so both answers occur."""
    g = pour_graph
    assert g.connects(np.array([0]), np.array([len(g.nodes) - 1]))  # no cut: connected
    centre = np.median(g.decoded.mu, axis=0)
    g.set_obstacles(*metric((centre, 0.12, 20.0)), hard=True, clearance=0.01)
    finite = np.isfinite(g.weights)
    rows = np.repeat(np.arange(len(g.nodes)), np.diff(g.indptr))
    adj = csr_matrix((np.ones(finite.sum()), (rows[finite], g.indices[finite])),
                     shape=(len(g.nodes),) * 2)  # fmt: skip
    count, labels = connected_components(adj, directed=False)
    assert count > 1
    rng = np.random.default_rng(0)
    answers = []
    for _ in range(300):
        a = g.block_around(g.nodes[rng.integers(len(g.nodes))])
        b = np.concatenate([g.block_around(g.nodes[rng.integers(len(g.nodes))]) for _ in range(2)])
        expected = bool(np.intersect1d(labels[a], labels[b]).size)
        assert g.connects(a, b) == expected
        assert g.connects(b, a) == expected
        answers.append(expected)
    assert any(answers) and not all(answers)
    assert not g.connects(np.zeros(0, dtype=np.int64), np.arange(9))
    g.set_obstacles()
