"""A monotone piecewise-cubic (PCHIP) curve through points, sampled, compiled for the replan.

The same interpolant as scipy.interpolate.PchipInterpolator (Fritsch-Butland slopes at the
interior points, Moler's one-sided three-point slopes at the ends, cubic Hermite pieces; the
tests hold it to scipy's values within 1e-12). It is compiled because scipy's construction and
evaluation cost 1.2 ms of the 9.5 ms of a pour re-plan (profiled, 400 re-plans), more than the
graph search; the same curve here takes a few microseconds.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """The one-sided three-point slope at an end, kept to the shape of the data."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


@njit(cache=True)
def pchip_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(n, D) the PCHIP's slopes dy/dt at the points y (n, D), t (n,) strictly increasing."""
    n, dims = y.shape
    d = np.zeros((n, dims))
    h = t[1:] - t[:-1]
    for c in range(dims):
        m = (y[1:, c] - y[:-1, c]) / h  # the data's slopes between the points
        if n == 2:
            d[0, c] = d[1, c] = m[0]
            continue
        for k in range(1, n - 1):
            m0, m1 = m[k - 1], m[k]
            if m0 == 0.0 or m1 == 0.0 or np.sign(m0) != np.sign(m1):
                continue  # a turning point of the data: a flat slope (no overshoot)
            w1, w2 = 2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]
            d[k, c] = (w1 + w2) / (w1 / m0 + w2 / m1)  # the weighted harmonic mean
        d[0, c] = _end_slope(h[0], h[1], m[0], m[1])
        d[n - 1, c] = _end_slope(h[n - 2], h[n - 3], m[n - 2], m[n - 3])
    return d


@njit(cache=True)
def pchip(t: np.ndarray, y: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(len(u), D) the PCHIP through points y (n >= 2, D) at parameters t (n,), strictly
    increasing, sampled at u (beyond the ends: the end pieces continued, as scipy does)."""
    n, dims = y.shape
    d = pchip_slopes(t, y)
    out = np.empty((len(u), dims))
    for s in range(len(u)):
        i = min(max(np.searchsorted(t, u[s], side="right") - 1, 0), n - 2)
        h, x = t[i + 1] - t[i], u[s] - t[i]
        for c in range(dims):
            slope = (y[i + 1, c] - y[i, c]) / h
            a = (d[i, c] + d[i + 1, c] - 2.0 * slope) / h
            out[s, c] = ((a / h * x + (slope - d[i, c]) / h - a) * x + d[i, c]) * x + y[i, c]
    return out
