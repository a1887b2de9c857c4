"""Our cached graph and compiled search against the published approach (bench/planner.py's
networkx baseline): the same shortest-path lengths on the same weights, with and without
obstacles."""

from __future__ import annotations

import numpy as np

from bench.planner import networkx_graph, networkx_shortest
from geometry.spheres import Spheres
from planner.graph_search import node_to_nodes


def test_same_lengths_as_networkx(pour_graph):
    g = pour_graph
    base = networkx_graph(g)
    rng = np.random.default_rng(3)
    for k in (0, 1, 2, 4):
        spheres = Spheres.at_rest(g.midpoints[rng.choice(len(g.edges), k)], 0.05)
        g.set_obstacles(spheres, 20.0)
        try:
            s, t = (int(v) for v in rng.choice(len(g.nodes), 2, replace=False))
            path, length = node_to_nodes(g, s, [t])
            nx_path, nx_length = networkx_shortest(base, g, spheres, 20.0, s, t)
        finally:
            g.set_obstacles()
        assert np.isclose(length, nx_length, rtol=1e-9), (k, length, nx_length)
        assert path[0] == nx_path[0] and path[-1] == nx_path[-1]
