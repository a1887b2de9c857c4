"""The decoder's outputs on a fine latent grid, interpolated: the planner's decoder at run time.

LatentGraph decodes a grid FINE times as dense as its nodes once, at build time, and stores per
point the channels (mu, log sigma, m, log s); log, because sigma and s vary over orders of
magnitude. Interpolating them is bicubic (Catmull-Rom: exact at the grid points); m is
renormalised. straight_lengths also takes the Riemannian lengths of straight latent segments
(planner.curve_length's discrete length: the ambient factor of the obstacles at each step's
mean position) in the same compiled pass, with no array per sample, and greedy_shortcut walks
the planner's shortcut (planner.geodesic) with them, one candidate at a time. (Decoded by the
model, the shortcut's candidates were screened on a bilinear interpolation and the greedy's
picks decoded in 4-5 batches: 45% of a replan's time on the pour benchmark.)
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _catmull_rom(t, out):
    """The weights of the 4 taps (-1, 0, 1, 2) of the Catmull-Rom cubic at t in [0, 1]."""
    t2 = t * t
    t3 = t2 * t
    out[0] = 0.5 * (2.0 * t2 - t3 - t)
    out[1] = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0)
    out[2] = 0.5 * (4.0 * t2 - 3.0 * t3 + t)
    out[3] = 0.5 * (t3 - t2)


@njit(cache=True)
def _channels(field, m, u0, u1, wi, wj, out):
    """out (C,): the bicubic interpolation of field (m * m, C), the values on an m x m grid (row
    i * m + j), at grid coordinates (u0, u1), clamped into [0, m - 1]; the taps beyond the edge
    repeat its last row or column. wi, wj: (4,) scratch."""
    u0, u1 = min(max(u0, 0.0), m - 1.0), min(max(u1, 0.0), m - 1.0)
    i, j = min(int(u0), m - 2), min(int(u1), m - 2)
    _catmull_rom(u0 - i, wi)
    _catmull_rom(u1 - j, wj)
    out[:] = 0.0
    for a in range(4):
        row = min(max(i - 1 + a, 0), m - 1) * m
        for c in range(4):
            k = row + min(max(j - 1 + c, 0), m - 1)
            w = wi[a] * wj[c]
            for ch in range(field.shape[1]):
                out[ch] += w * field[k, ch]


@njit(cache=True)
def _decoding(v, P, Q):
    """The channels v (mu, log sigma, m, log s) as decoder outputs, in place: exp, unit m."""
    for k in range(P, 2 * P):
        v[k] = np.exp(v[k])
    n = 0.0
    for k in range(2 * P, 2 * P + Q):
        n += v[k] * v[k]
    n = np.sqrt(n)
    for k in range(2 * P, 2 * P + Q):
        v[k] /= n
    v[-1] = np.exp(v[-1])


@njit(cache=True)
def decode_on_field(field, m, lo, scale, z, P, Q):
    """(B, 2P + Q + 1) the decoder outputs (mu, sigma, m, s) at latent points z (B, 2),
    interpolated; grid coordinates are (z - lo) * scale."""
    out = np.empty((len(z), field.shape[1]))
    wi, wj = np.empty(4), np.empty(4)
    for b in range(len(z)):
        _channels(field, m, (z[b, 0] - lo[0]) * scale[0], (z[b, 1] - lo[1]) * scale[1], wi, wj,
                  out[b])  # fmt: skip
        _decoding(out[b], P, Q)
    return out


@njit(cache=True)
def _segment_length(field, m, lo, scale, P, Q, a, b, spacing, centres, sq, eta, reach2, limit,
                    prev, cur, wi, wj):  # fmt: skip
    """The Riemannian length of the straight latent segment from a (2,) to b on the field (see
    straight_lengths), or, once its samples so far are longer than `limit`, that partial length
    (inf if blocked); prev, cur: (C,) and wi, wj: (4,) scratch."""
    C = field.shape[1]
    d0, d1 = b[0] - a[0], b[1] - a[1]
    count = max(2, int(np.ceil(np.sqrt(d0 * d0 + d1 * d1) / spacing)) + 1)
    total = 0.0
    blocked = False
    for t in range(count):
        f = t / (count - 1)
        _channels(field, m, (a[0] + f * d0 - lo[0]) * scale[0], (a[1] + f * d1 - lo[1]) * scale[1],
                  wi, wj, cur)  # fmt: skip
        _decoding(cur, P, Q)
        for k in range(len(reach2)):
            d2 = 0.0
            for j in range(P):
                d2 += (cur[j] - centres[k, j]) ** 2
            blocked = blocked or d2 < reach2[k]
        if blocked:  # inf whatever the rest: no need to decode it
            return np.inf
        if t > 0:
            pos, ori = 0.0, 0.0
            for j in range(2 * P):
                pos += (cur[j] - prev[j]) ** 2
            for j in range(2 * P, C):
                ori += (cur[j] - prev[j]) ** 2
            factor = 1.0
            for k in range(len(eta)):
                d2 = 0.0
                for j in range(P):
                    d2 += (0.5 * (cur[j] + prev[j]) - centres[k, j]) ** 2
                factor += eta[k] * np.exp(d2 * sq[k])
            total += np.sqrt(factor * pos + ori)
            if total > limit:
                break
        prev[:] = cur
    return total


@njit(cache=True)
def straight_lengths(field, m, lo, scale, P, Q, a, b, spacing, centres, sq, eta, reach2):
    """(S,) the Riemannian lengths of the straight latent segments from each row of a (S, 2) to the
    same row of b, each sampled at max(2, ceil(|b - a| / spacing) + 1) evenly spaced points and
    decoded on the field: the sum over consecutive samples of sqrt(a(mean mu) (|d mu|^2 + |d
    sigma|^2) + |d m|^2 + |d s|^2), with the ambient factor of the spheres (centres (K, P), sq = -1
    / (2 w^2), w the bump's width (planner.ambient), eta); inf where a sample's mu lies within
    sqrt(reach2[k]) of centre k (reach2: (K,), or empty: no keep-out)."""
    C = field.shape[1]
    out = np.empty(len(a))
    prev, cur, wi, wj = np.empty(C), np.empty(C), np.empty(4), np.empty(4)
    for s in range(len(a)):
        out[s] = _segment_length(field, m, lo, scale, P, Q, a[s], b[s], spacing, centres, sq, eta,
                                 reach2, np.inf, prev, cur, wi, wj)  # fmt: skip
    return out


@njit(cache=True)
def greedy_shortcut(field, m, lo, scale, P, Q, points, step, runs, no_longer, spacing, centres,
                    sq, eta, reach2):  # fmt: skip
    """(indices of the points kept, lengths of the segments between them): from point 0 (of
    points (n, 2), step (n - 1,) the path's lengths between them) to the last, each step to the
    farthest of the points `runs` (ascending, int64) on, or the last if nearer, whose straight
    segment (straight_lengths) is no longer than `no_longer` x the path through the points it
    skips; else to the next point, at the path's own length."""
    n, C = len(points), field.shape[1]
    cum = np.zeros(n)
    for k in range(n - 1):
        cum[k + 1] = cum[k] + step[k]
    kept = np.empty(n, dtype=np.int64)
    seg = np.empty(n)
    prev, cur, wi, wj = np.empty(C), np.empty(C), np.empty(4), np.empty(4)
    kept[0], count, i = 0, 1, 0
    while i < n - 1:
        nxt, length, last = i + 1, step[i], -1
        for r in range(len(runs) - 1, -1, -1):
            j = min(i + runs[r], n - 1)
            if j <= i + 1 or j == last:
                continue
            last = j
            limit = no_longer * (cum[j] - cum[i])
            straight = _segment_length(field, m, lo, scale, P, Q, points[i], points[j], spacing,
                                       centres, sq, eta, reach2, limit, prev, cur, wi,
                                       wj)  # fmt: skip
            if straight <= limit:
                nxt, length = j, straight
                break
        seg[count - 1] = length
        kept[count] = nxt
        count += 1
        i = nxt
    return kept[:count], seg[: count - 1]
