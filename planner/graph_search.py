"""Shortest paths on the latent graph: A* with early stop at the goal, compiled with numba.

The graph is a CSR adjacency (indptr, indices, weights; inf = no edge). The search starts from
several nodes, each entered at a cost (the start's latent code joined to the nodes around it), and
ends at several, each left at a cost (the nodes around the goal's two codes, one per sign of its
quaternion), so it finds the shortest way from the start code to the nearer goal code. The
heuristic is that of landmarks (ALT): with d_L the obstacle-free distances from a landmark node L,
|d_L(t) - d_L(n)| is at most the obstacle-free distance from n to t, and obstacles only lengthen
edges, so it stays admissible and consistent with them; the largest over a few landmarks on the
graph's rim is taken, for each goal code's nodes apart. On the pour benchmark's replans it
settles about 1,200 nodes where Dijkstra settles 4,800; the latent distance times the smallest
weight per latent length, the heuristic before, is a hundredth of a typical edge's weight there
and settled as many as Dijkstra. Compiled once per machine, cached next to this file.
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
def _heuristic(landmarks, v, lo, hi):
    """A lower bound on the distance from node v to the nearest target: over the target groups
    g the least of the largest gap, over the landmarks L, between d(L, v) and [lo_gL, hi_gL],
    the range of d(L, t) over the group's targets t (by the triangle inequality no more than
    d(v, t) for each of them)."""
    h = np.inf
    for g in range(lo.shape[0]):
        hg = 0.0
        for k in range(landmarks.shape[1]):
            d = landmarks[v, k]
            hg = max(hg, lo[g, k] - d, d - hi[g, k])
        h = min(h, hg)
    return h


@njit(cache=True)
def _ranges(landmarks, targets, groups):
    """(lo, hi) (G, L): the least and largest landmark distances over each group's targets."""
    G, L = groups.max() + 1, landmarks.shape[1]
    lo, hi = np.full((G, L), np.inf), np.full((G, L), -np.inf)
    for k in range(len(targets)):
        for j in range(L):
            lo[groups[k], j] = min(lo[groups[k], j], landmarks[targets[k], j])
            hi[groups[k], j] = max(hi[groups[k], j], landmarks[targets[k], j])
    return lo, hi


@njit(cache=True)
def astar(
    indptr, indices, weights, landmarks, sources, source_cost, targets, target_cost, groups, bound
):
    """Shortest path from any of `sources` (int64, entered at `source_cost`) to any of
    `targets` (int64, left at `target_cost` each, >= 0): (node path, total length, index into
    targets of the node it leaves by); an empty path, inf and -1 if none shorter than `bound`
    (inf: none at all) is reachable.
    landmarks (n, L): the obstacle-free distances from L nodes to every node, for the
    heuristic (L = 0: Dijkstra); groups: each target's group (int64, 0 to G - 1: targets near
    each other, the nodes around one goal code), the heuristic bounds the distance to each
    group apart. The search stops when no open node can beat the best finished total."""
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
    lo, hi = _ranges(landmarks, targets, groups)
    h = np.full(n, -1.0)  # the heuristic, once computed
    size = 0
    for k in range(len(sources)):
        s = sources[k]
        if source_cost[k] < dist[s]:
            dist[s] = source_cost[k]
            h[s] = _heuristic(landmarks, s, lo, hi)
            size = _heap_push(keys, vals, size, dist[s] + h[s], s)
    best, best_node = bound, -1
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
                if h[v] < 0.0:
                    h[v] = _heuristic(landmarks, v, lo, hi)
                size = _heap_push(keys, vals, size, alt + h[v], v)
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


@njit(cache=True)
def _distances(indptr, indices, weights, source):
    """(n,) shortest-path lengths from node `source` to every node (Dijkstra, inf if none)."""
    n = len(indptr) - 1
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    keys = np.empty(len(indices) + 1)
    vals = np.empty(len(indices) + 1, dtype=np.int64)
    dist[source] = 0.0
    size = _heap_push(keys, vals, 0, 0.0, source)
    while size > 0:
        du, u, size = _heap_pop(keys, vals, size)
        if done[u]:
            continue
        done[u] = True
        for k in range(indptr[u], indptr[u + 1]):
            v = indices[k]
            alt = du + weights[k]
            if alt < dist[v]:
                dist[v] = alt
                size = _heap_push(keys, vals, size, alt, v)
    return dist


@njit(cache=True)
def reachable(indptr, indices, weights, sources, targets):
    """Whether some node of `sources` and some node of `targets` are joined by edges of finite
    weight. Breadth-first from both sets at once, one node from the smaller frontier at a time:
    it stops where the two meet, or when one side has no node left to visit (then that side is
    walled off, and it alone was searched). On the pour graph 0.07 ms at the median (0.3 at p90)
    for two 3 x 3 blocks of nodes, against 0.5 ms for labelling every component."""
    n = len(indptr) - 1
    side = np.zeros(n, dtype=np.int8)  # 1: reached from the sources, 2: from the targets
    queue = (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
    head = np.zeros(2, dtype=np.int64)
    tail = np.zeros(2, dtype=np.int64)
    for s in sources:
        if side[s] == 0:
            side[s] = 1
            queue[0][tail[0]] = s
            tail[0] += 1
    for t in targets:
        if side[t] == 1:
            return True
        if side[t] == 0:
            side[t] = 2
            queue[1][tail[1]] = t
            tail[1] += 1
    while head[0] < tail[0] and head[1] < tail[1]:
        k = 0 if tail[0] - head[0] <= tail[1] - head[1] else 1
        mine, other = k + 1, 2 - k
        q = queue[k]
        u = q[head[k]]
        head[k] += 1
        for e in range(indptr[u], indptr[u + 1]):
            if weights[e] < np.inf:
                v = indices[e]
                if side[v] == other:
                    return True
                if side[v] == 0:
                    side[v] = mine
                    q[tail[k]] = v
                    tail[k] += 1
    return False


def landmark_distances(indptr, indices, weights, count: int) -> np.ndarray:
    """(n, count) shortest-path lengths from `count` landmarks to every node of a connected
    graph: each landmark the node farthest from those before it (the first: farthest from node
    0), so that they spread along the graph's rim, where they bound the most paths."""
    far = _distances(indptr, indices, weights, 0)
    out = np.empty((len(far), count))
    for k in range(count):
        out[:, k] = _distances(indptr, indices, weights, int(np.argmax(far)))
        far = out[:, : k + 1].min(axis=1)
    return out


def node_to_nodes(graph, source: int, targets) -> tuple[np.ndarray, float]:
    """(path, length) on a LatentGraph from one node to the nearest of `targets` (node indices),
    without entry or exit costs."""
    t = np.asarray(targets, dtype=np.int64)
    s = np.array([source], dtype=np.int64)
    g = graph
    zero = np.zeros(len(t), dtype=np.int64)
    path, length, _ = astar(g.indptr, g.indices, g.weights, g.landmarks, s, np.zeros(1), t,
                            np.zeros(len(t)), zero, np.inf)  # fmt: skip
    return path, length


def warm_up() -> None:
    """Load (or compile, the first time on a machine) the search before it is timed."""
    indptr = np.array([0, 1, 2], dtype=np.int64)
    indices = np.array([1, 0], dtype=np.int64)
    one, zero = np.array([1], dtype=np.int64), np.array([0], dtype=np.int64)
    w = np.ones(2)
    astar(indptr, indices, w, landmark_distances(indptr, indices, w, 1), zero, np.zeros(1), one,
          np.zeros(1), zero, np.inf)  # fmt: skip
