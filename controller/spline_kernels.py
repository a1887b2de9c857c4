"""Compiled (numba) arithmetic of a PosePath's construction: a 7-component cubic spline over the
scaled arc length s (position, quaternion components, scipy's piecewise-polynomial layout) and
its kinematics. Building a re-planned path is otherwise dozens of small numpy operations per
spline (measured here: 6.8 ms of a 73-sample path against 0.7 ms for scipy's spline solve).

The kinematics are those of `PosePath.evaluate`, at s_dot = 1: with Q the un-normalised
quaternion part, omega_s = 2 vec(Q' conj(Q)) / |Q|^2 and
omega_s' = 2 vec(Q'' conj(Q)) / |Q|^2 - 2 (Q . Q') / |Q|^2 omega_s.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _value_and_derivatives(c, i, t, v):
    """v[0], v[1], v[2] = the spline's value, first and second derivative in interval i at
    offset t (c: (4, m, 7), highest power first)."""
    for d in range(7):
        c0, c1, c2, c3 = c[0, i, d], c[1, i, d], c[2, i, d], c[3, i, d]
        v[0, d] = ((c0 * t + c1) * t + c2) * t + c3
        v[1, d] = (3.0 * c0 * t + 2.0 * c1) * t + c2
        v[2, d] = 6.0 * c0 * t + 2.0 * c1


@njit(cache=True)
def _angular(v, w, dw):
    """omega_s into w and omega_s' into dw from the value/derivative rows v; returns |Q|^2."""
    qw, qx, qy, qz = v[0, 3], v[0, 4], v[0, 5], v[0, 6]
    aw, ax, ay, az = v[1, 3], v[1, 4], v[1, 5], v[1, 6]
    bw, bx, by, bz = v[2, 3], v[2, 4], v[2, 5], v[2, 6]
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    g = 2.0 / n2
    w[0] = g * (qw * ax - aw * qx - (ay * qz - az * qy))
    w[1] = g * (qw * ay - aw * qy - (az * qx - ax * qz))
    w[2] = g * (qw * az - aw * qz - (ax * qy - ay * qx))
    k = g * (qw * aw + qx * ax + qy * ay + qz * az)
    dw[0] = g * (qw * bx - bw * qx - (by * qz - bz * qy)) - k * w[0]
    dw[1] = g * (qw * by - bw * qy - (bz * qx - bx * qz)) - k * w[1]
    dw[2] = g * (qw * bz - bw * qz - (bx * qy - by * qx)) - k * w[2]
    return n2


@njit(cache=True)
def spline_arc_length(x, c, gauss_x, gauss_w, rho):
    """The spline's own scaled arc length at its knots x (m + 1,): the integral of
    sqrt(|p'|^2 + rho^2 |omega_s|^2) over each interval by Gauss-Legendre quadrature."""
    m = x.shape[0] - 1
    s = np.zeros(m + 1)
    v = np.empty((3, 7))
    w, dw = np.empty(3), np.empty(3)
    for i in range(m):
        h = x[i + 1] - x[i]
        acc = 0.0
        for j in range(gauss_x.shape[0]):
            _value_and_derivatives(c, i, 0.5 * h * (gauss_x[j] + 1.0), v)
            _angular(v, w, dw)
            dp2 = v[1, 0] ** 2 + v[1, 1] ** 2 + v[1, 2] ** 2
            acc += gauss_w[j] * np.sqrt(dp2 + rho * rho * (w[0] ** 2 + w[1] ** 2 + w[2] ** 2))
        s[i + 1] = s[i] + 0.5 * h * acc
    return s


@njit(cache=True)
def spline_grid(x, c, per_interval):
    """The spline on a grid of `per_interval` points per interval and the last knot: grid s (n,),
    positions (n, 3), unit quaternions (n, 4), and |p'|, |omega_s|, |p''|, |omega_s'| (n,) each."""
    m = x.shape[0] - 1
    n = m * per_interval + 1
    g = np.empty(n)
    pos, quat = np.empty((n, 3)), np.empty((n, 4))
    sp, sw, cp, cw = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    v = np.empty((3, 7))
    w, dw = np.empty(3), np.empty(3)
    for k in range(n):
        if k < n - 1:
            i = k // per_interval
            t = (k % per_interval) / per_interval * (x[i + 1] - x[i])
            g[k] = x[i] + t
        else:
            i = m - 1
            t = x[m] - x[m - 1]
            g[k] = x[m]
        _value_and_derivatives(c, i, t, v)
        n2 = _angular(v, w, dw)
        inv = 1.0 / np.sqrt(n2)
        for d in range(3):
            pos[k, d] = v[0, d]
        for d in range(4):
            quat[k, d] = v[0, 3 + d] * inv
        sp[k] = np.sqrt(v[1, 0] ** 2 + v[1, 1] ** 2 + v[1, 2] ** 2)
        cp[k] = np.sqrt(v[2, 0] ** 2 + v[2, 1] ** 2 + v[2, 2] ** 2)
        sw[k] = np.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
        cw[k] = np.sqrt(dw[0] ** 2 + dw[1] ** 2 + dw[2] ** 2)
    return g, pos, quat, sp, sw, cp, cw


def warm_up() -> None:
    """Compile (or load from numba's cache) both kernels now."""
    x = np.array([0.0, 1.0])
    c = np.zeros((4, 1, 7))
    c[3, 0, 3] = 1.0
    spline_arc_length(x, c, np.zeros(1), np.ones(1), 1.0)
    spline_grid(x, c, 2)
