"""Shortest paths on the latent graph: A* with early stop at the goal, compiled with numba.

The graph is a CSR adjacency (indptr, indices, weights; inf = no edge). The search starts from
several nodes, each entered at a cost (the start's latent code joined to the nodes around it), and
ends at several, each left at a cost (the nodes around the goal's two codes, one per sign of its
quaternion), so it finds the shortest way from the start code to the nearer goal code. The
heuristic rho min_g |z_n - z_g| is admissible when rho is at most the smallest
ratio of an edge's weight to its latent length: obstacles only lengthen edges, so rho from the
obstacle-free weights stays valid (rho = 0 gives Dijkstra). Compiled once per machine, cached next
to this file.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _heap_push(keys, vals, size, key, val):
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@njit(cache=True)
def _heap_pop(keys, vals, size):
    key, val = keys[0], vals[0]
    size -= 1
    keys[0], vals[0] = keys[size], vals[size]
    i = 0
    while True:
        left, right, smallest = 2 * i + 1, 2 * i + 2, i
        if left < size and keys[left] < keys[smallest]:
            smallest = left
        if right < size and keys[right] < keys[smallest]:
            smallest = right
        if smallest == i:
            break
        keys[smallest], keys[i] = keys[i], keys[smallest]
        vals[smallest], vals[i] = vals[i], vals[smallest]
        i = smallest
    return key, val, size


@njit(cache=True)
def astar(indptr, indices, weights, nodes, rho, sources, source_cost, targets, target_cost):
    """Shortest path from any of `sources` (int64, entered at `source_cost`) to any of
    `targets` (int64, left at `target_cost` each, >= 0): (node path, total length, index into
    targets of the node it leaves by); an empty path, inf and -1 if none is reachable. The
    search stops when no open node can beat the best finished total."""
    n = len(indptr) - 1
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    cap = len(indices) + n + len(sources) + 1
    keys = np.empty(cap)
    vals = np.empty(cap, dtype=np.int64)
    exit_cost = np.full(n, np.inf)
    exit_index = np.full(n, -1, dtype=np.int64)
    for k in range(len(targets)):
        t = targets[k]
        if target_cost[k] < exit_cost[t]:
            exit_cost[t] = target_cost[k]
            exit_index[t] = k
    gx, gy = nodes[targets, 0], nodes[targets, 1]
    size = 0
    for k in range(len(sources)):
        s = sources[k]
        if source_cost[k] < dist[s]:
            dist[s] = source_cost[k]
            h = rho * np.sqrt(np.min((nodes[s, 0] - gx) ** 2 + (nodes[s, 1] - gy) ** 2))
            size = _heap_push(keys, vals, size, dist[s] + h, s)
    best, best_node = np.inf, -1
    while size > 0:
        key, u, size = _heap_pop(keys, vals, size)
        if key >= best:
            break
        if done[u]:
            continue
        done[u] = True
        du = dist[u]
        if du + exit_cost[u] < best:
            best, best_node = du + exit_cost[u], u
        for k in range(indptr[u], indptr[u + 1]):
            v = indices[k]
            w = weights[k]
            if done[v] or not w < np.inf:
                continue
            alt = du + w
            if alt < dist[v]:
                dist[v] = alt
                prev[v] = u
                h = rho * np.sqrt(np.min((nodes[v, 0] - gx) ** 2 + (nodes[v, 1] - gy) ** 2))
                size = _heap_push(keys, vals, size, alt + h, v)
    if best_node < 0:
        return np.empty(0, dtype=np.int64), np.inf, -1
    count = 1
    v = best_node
    while prev[v] >= 0:
        v = prev[v]
        count += 1
    path = np.empty(count, dtype=np.int64)
    v = best_node
    for i in range(count - 1, -1, -1):
        path[i] = v
        v = prev[v]
    return path, best, exit_index[best_node]


def node_to_nodes(graph, source: int, targets) -> tuple[np.ndarray, float]:
    """(path, length) on a LatentGraph from one node to the nearest of `targets` (node indices),
    without entry or exit costs."""
    t = np.asarray(targets, dtype=np.int64)
    s = np.array([source], dtype=np.int64)
    g = graph
    path, length, _ = astar(g.indptr, g.indices, g.weights, g.nodes, g.rho, s, np.zeros(1), t,
                            np.zeros(len(t)))  # fmt: skip
    return path, length


def warm_up() -> None:
    """Load (or compile, the first time on a machine) the search before it is timed."""
    indptr = np.array([0, 1, 2], dtype=np.int64)
    indices = np.array([1, 0], dtype=np.int64)
    one, zero = np.array([1], dtype=np.int64), np.array([0], dtype=np.int64)
    astar(indptr, indices, np.ones(2), np.zeros((2, 2)), 0.0, zero, np.zeros(1), one, np.zeros(1))
