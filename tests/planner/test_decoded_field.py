"""The compiled kernels on the decoded field (planner.decoded_field) against the same arithmetic
in numpy and Python: straight-segment lengths taken sample by sample (decode every sample,
planner.curve_length's lengths), and the shortcut's greedy walk."""

from __future__ import annotations

import numpy as np
import pytest

from planner.geodesic import NO_LONGER, RUNS, GeodesicPlanner, greedy_shortcut
from planner.graph_search import node_to_nodes
from tests.planner.metric_spheres import metric


@pytest.mark.parametrize("hard", [False, True])
def test_straight_lengths_match_the_sampled_ones(pour_graph, hard):
    g = pour_graph
    planner = GeodesicPlanner(g.vae, g)
    rng = np.random.default_rng(5)
    a = g.nodes[rng.integers(len(g.nodes), size=200)]
    b = np.clip(a + rng.normal(0.0, 5 * g.spacing, a.shape), g.lo, g.hi)
    centres = g.decoded.mu[rng.integers(len(g.nodes), size=3)]
    g.set_obstacles(*metric(*[(c, 0.04, 20.0) for c in centres]), hard=hard, clearance=0.01)
    try:
        fast = g.straight_lengths(a, b)
        slow = planner._sampled_lengths(a, b)  # all in the box: decoded on the field
        assert np.array_equal(np.isinf(fast), np.isinf(slow))
        assert np.isinf(fast).any() == hard  # some segments enter a keep-out when it is hard
        finite = np.isfinite(fast)
        # (the sampled path sums each run with the joint to the next and subtracts it again: off
        # by up to 7e-10 relative where that joint is 1e5 times longer)
        np.testing.assert_allclose(fast[finite], slow[finite], rtol=1e-8)
        assert np.all(fast[finite] > 0)
    finally:
        g.set_obstacles()


@pytest.mark.parametrize("hard", [False, True])
def test_compiled_shortcut_walks_as_the_python_one(pour_graph, hard):
    """On node paths of the pour graph searched past an obstacle, the compiled greedy keeps the
    same points with the same lengths as the Python one on the same straight lengths."""
    g = pour_graph
    rng = np.random.default_rng(6)
    g.set_obstacles(*metric((g.decoded.mu[5050], 0.05, 20.0)), hard=hard, clearance=0.01)
    try:
        walks = 0
        for _ in range(10):
            s, t = rng.integers(len(g.nodes), size=2)
            path, length = node_to_nodes(g, int(s), [int(t)])
            if not np.isfinite(length) or len(path) < 3:
                continue
            points = g.nodes[path]
            step = g.straight_lengths(points[:-1], points[1:])
            kept, seg = g.shortcut(points, step, RUNS, NO_LONGER)
            ref_kept, ref_seg = greedy_shortcut(
                step, lambda i, j, p=points: g.straight_lengths(p[[i]], p[[j]])[0]
            )
            np.testing.assert_array_equal(kept, ref_kept)
            np.testing.assert_allclose(seg, ref_seg, rtol=1e-12)
            assert kept[0] == 0 and kept[-1] == len(points) - 1 and len(kept) < len(points)
            walks += 1
        assert walks >= 5
    finally:
        g.set_obstacles()
