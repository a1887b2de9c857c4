"""Compiled re-weighting of the latent graph's edges for spherical obstacles (planner.latent_graph).

A pass over the decoded edge midpoints finds the edges within an obstacle's influence radius,
recomputes only their weights w = sqrt(a(mid) pos + ori) (planner.ambient), and resets to the
obstacle-free weight every edge that an earlier call had changed and this one does not. Measured
on the pour graph (39,402 edges, 4 obstacles, ~38,000 edges in range): a KD-tree query plus
numpy set operations took 12 ms a call; one compiled pass, a scalar exp per edge and obstacle,
1.2 ms; now a pass that vectorises takes the squared distances (one coordinate row at a time),
numpy's vectorised exp the exponentials, and a second pass writes the weights: 0.6 ms. With
the obstacles' rows taken out of the inner loops and the factors summed in a vectorising loop
before the pass that writes: 2 obstacles on this (slower) VM, 1.0 ms against 1.9 ms (same
run). The hard mode's cut (hard_cut) takes the midpoints' distances from the same pass.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def reweight_edges(
    mid_t, pos, ori, base, slots, weights, centres, scale, eta, reach2, changed, scratch,
    cut2, mid_cut,
) -> int:  # fmt: skip
    """Update `weights` (CSR entries, via `slots` (E, 2)) in place for the obstacles (centres (K,
    P), scale = -1 / (2 w^2) of each sphere, w its bump's width (planner.ambient), eta, squared
    influence radii reach2); mid_t (P, E) the edge midpoints by coordinate; `changed` (E,) bool
    marks the edges whose weight differs from `base`, read and updated; scratch: (float (K', E),
    bool (K', E), float (E,), bool (E,)), K' >= K, worked in. On the way, mid_cut (E,) bool is set
    where a midpoint lies within sqrt(cut2[k]) of centre k (the hard mode's cut, hard_cut; cut2 < 0:
    nowhere). Returns the number of edges written."""
    exponent, near = scratch[0][: len(eta)], scratch[1][: len(eta)]
    _exponents(mid_t, centres, scale, reach2, exponent, near, cut2, mid_cut)
    np.exp(exponent, out=exponent)
    return _write(exponent, near, eta, pos, ori, base, slots, weights, changed, *scratch[2:])


@njit(cache=True)
def _exponents(mid_t, centres, scale, reach2, out, near, cut2, mid_cut):
    """near[k, e]: edge e's midpoint within obstacle k's influence radius; out[k, e] its
    -d^2 / (2 r_k^2) there, 0 elsewhere (values exp takes on its fast path); mid_cut[e]: the
    midpoint within sqrt(cut2[k]) of some centre k. Loops that vectorise, on rows taken out of
    the loop."""
    mid_cut[:] = False
    for k in range(centres.shape[0]):
        d2 = out[k]
        _squared_distances(mid_t, centres[k], d2)
        near_k, r2, c2, sc = near[k], reach2[k], cut2[k], scale[k]
        for e in range(len(d2)):
            x = d2[e]
            mid_cut[e] |= x <= c2
            near_k[e] = x < r2
            d2[e] = x * sc if near_k[e] else 0.0


@njit(cache=True)
def _squared_distances(points_t, centre, out):
    """out (n,): the squared distances of the points (points_t (P, n), by coordinate) to
    centre (P,), in a loop that vectorises: over the points innermost, one coordinate at a
    time."""
    out[:] = 0.0
    for i in range(points_t.shape[0]):
        row, c = points_t[i], centre[i]
        for e in range(len(out)):
            out[e] += (row[e] - c) * (row[e] - c)


@njit(cache=True)
def _write(factor, near, eta, pos, ori, base, slots, weights, changed, a, close):
    """The weights from exp(exponents) `factor` (K, E) where `near`; see reweight_edges. a and
    close (E,) are worked in: the ambient factors summed obstacle by obstacle, in vectorising
    loops, then one pass writes the edges that change."""
    a[:] = 1.0
    close[:] = False
    for k in range(factor.shape[0]):
        f_k, near_k, eta_k = factor[k], near[k], eta[k]
        for e in range(len(a)):
            a[e] += eta_k * f_k[e] if near_k[e] else 0.0
            close[e] |= near_k[e]
    n_written = 0
    for e in range(len(a)):
        if close[e]:
            w = np.sqrt(a[e] * pos[e] + ori[e])
            changed[e] = True
        elif changed[e]:
            w = base[e]
            changed[e] = False
        else:
            continue
        weights[slots[e, 0]] = w
        weights[slots[e, 1]] = w
        n_written += 1
    return n_written


@njit(cache=True)
def hard_cut(node_t, ends_a, ends_b, centres, cut2, mid_cut, inside, d2):
    """The edges the hard mode cuts, ascending: those with an end node (positions node_t
    (P, n) by coordinate) within sqrt(cut2[k]) of centre k (centres (K, P)) or with mid_cut set
    (reweight_edges sets it for the midpoints); ends_a, ends_b (E,) the edges' end nodes;
    inside (n,) bool and d2 (n,) float worked in. Measured on the pour graph with 2 spheres,
    with reweight_edges's part: 0.3 ms, against 1.4 ms for two KD-tree ball queries per sphere
    and numpy's gathers."""
    inside[:] = False
    for k in range(centres.shape[0]):
        _squared_distances(node_t, centres[k], d2)
        for i in range(len(d2)):
            inside[i] |= d2[i] <= cut2[k]
    cut = np.empty(len(mid_cut), dtype=np.int64)
    count = 0
    for e in range(len(mid_cut)):
        if mid_cut[e] or inside[ends_a[e]] or inside[ends_b[e]]:
            cut[count] = e
            count += 1
    return cut[:count]


@njit(cache=True)
def restore_edges(weights, slots, edges, values, changed):
    """Both CSR entries of each of `edges` (slots (E, 2)) set to values[e] (values (E,)), and
    changed[e] cleared: the hard mode's cut undone, the obstacle-free weights back."""
    for e in edges:
        w = values[e]
        weights[slots[e, 0]] = w
        weights[slots[e, 1]] = w
        changed[e] = False


@njit(cache=True)
def cut_edges(weights, slots, edges):
    """(len(edges),) the weights of `edges` (slots (E, 2)), each then set to inf at both CSR
    entries: the hard mode's cut."""
    saved = np.empty(len(edges))
    for i in range(len(edges)):
        e = edges[i]
        saved[i] = weights[slots[e, 0]]
        weights[slots[e, 0]] = np.inf
        weights[slots[e, 1]] = np.inf
    return saved


@njit(cache=True)
def uncut_edges(weights, slots, edges, saved):
    """The weights cut_edges saved, back at both CSR entries of each of `edges`."""
    for i in range(len(edges)):
        e = edges[i]
        weights[slots[e, 0]] = saved[i]
        weights[slots[e, 1]] = saved[i]
