"""Compiled re-weighting of the latent graph's edges for spherical obstacles (planner.latent_graph).

A pass over the decoded edge midpoints finds the edges within an obstacle's influence radius,
recomputes only their weights w = sqrt(a(mid) pos + ori) (planner.ambient), and resets to the
obstacle-free weight every edge that an earlier call had changed and this one does not. Measured
on the pour graph (39,402 edges, 4 obstacles, ~38,000 edges in range): a KD-tree query plus
numpy set operations took 12 ms a call; one compiled pass, a scalar exp per edge and obstacle,
1.2 ms; now a pass that vectorises takes the squared distances (one coordinate row at a time),
numpy's vectorised exp the exponentials, and a second pass writes the weights: 0.6 ms.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def reweight_edges(
    mid_t, pos, ori, base, slots, weights, centres, scale, eta, reach2, changed, scratch
) -> int:
    """Update `weights` (CSR entries, via `slots` (E, 2)) in place for the obstacles (centres
    (K, P), scale = -1 / (2 r^2) of each radius r, eta, squared influence radii reach2);
    mid_t (P, E) the edge midpoints by coordinate; `changed` (E,) bool marks the edges whose
    weight differs from `base`, read and updated; scratch: (float (K', E), bool (K', E)),
    K' >= K, worked in. Returns the number of edges written."""
    exponent, near = scratch[0][: len(eta)], scratch[1][: len(eta)]
    _exponents(mid_t, centres, scale, reach2, exponent, near)
    np.exp(exponent, out=exponent)
    return _write(exponent, near, eta, pos, ori, base, slots, weights, changed)


@njit(cache=True)
def _exponents(mid_t, centres, scale, reach2, out, near):
    """near[k, e]: edge e's midpoint within obstacle k's influence radius; out[k, e] its
    -d^2 / (2 r_k^2) there, 0 elsewhere (values exp takes on its fast path). Loops that
    vectorise: over the edges innermost, one coordinate at a time."""
    for k in range(centres.shape[0]):
        d2 = out[k]
        d2[:] = 0.0
        for i in range(mid_t.shape[0]):
            row, c = mid_t[i], centres[k, i]
            for e in range(len(d2)):
                d2[e] += (row[e] - c) * (row[e] - c)
        for e in range(len(d2)):
            near[k, e] = d2[e] < reach2[k]
            d2[e] = d2[e] * scale[k] if near[k, e] else 0.0


@njit(cache=True)
def _write(factor, near, eta, pos, ori, base, slots, weights, changed):
    """The weights from exp(exponents) `factor` (K, E) where `near`; see reweight_edges."""
    n_written = 0
    for e in range(factor.shape[1]):
        a = 1.0
        close = False
        for k in range(factor.shape[0]):
            if near[k, e]:
                close = True
                a += eta[k] * factor[k, e]
        if close:
            w = np.sqrt(a * pos[e] + ori[e])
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
