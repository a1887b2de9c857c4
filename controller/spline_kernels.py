"""Compiled (numba) arithmetic of a PosePath's construction: a 7-component cubic spline over the
scaled arc length s (position, quaternion components, scipy's piecewise-polynomial layout), its
coefficients and its kinematics. Building a re-planned path is otherwise dozens of small numpy
operations per spline (measured here: 6.8 ms of a 73-sample path), and scipy's CubicSpline took
0.7-0.8 ms a call more, mostly its input handling. And the re-planner's turning of a geodesic's
samples onto the goal orientation (`turn_rows`: 539 us in numpy for 200 samples).

The kinematics are those of `PosePath.evaluate`, at s_dot = 1: with Q the un-normalised
quaternion part, omega_s = 2 vec(Q' conj(Q)) / |Q|^2 and
omega_s' = 2 vec(Q'' conj(Q)) / |Q|^2 - 2 (Q . Q') / |Q|^2 omega_s.
"""

from __future__ import annotations

import math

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
def pose_state(coef, i, x, sd, sdd):
    """PosePath.evaluate's 19 numbers in interval i (coef: (m, 4, 7), highest power first) at
    offset x, for s_dot = sd and s_ddot = sdd: position, unit quaternion, linear and angular
    velocity, linear and angular acceleration (p' sd, omega_s sd, p' sdd + p'' sd^2, omega_s
    sdd + omega_s' sd^2)."""
    x2 = x * x
    x3 = x2 * x
    v = np.empty((3, 7))
    for d in range(7):
        c0, c1, c2, c3 = coef[i, 0, d], coef[i, 1, d], coef[i, 2, d], coef[i, 3, d]
        v[0, d] = x3 * c0 + x2 * c1 + x * c2 + c3
        v[1, d] = 3.0 * x2 * c0 + 2.0 * x * c1 + c2
        v[2, d] = 6.0 * x * c0 + 2.0 * c1
    w, dw = np.empty(3), np.empty(3)
    n2 = _angular(v, w, dw)
    inv = 1.0 / math.sqrt(n2)
    sd2 = sd * sd
    out = np.empty(19)
    for k in range(3):
        out[k] = v[0, k]
        out[7 + k] = v[1, k] * sd
        out[10 + k] = w[k] * sd
        out[13 + k] = v[1, k] * sdd + v[2, k] * sd2
        out[16 + k] = w[k] * sdd + dw[k] * sd2
    for k in range(4):
        out[3 + k] = v[0, 3 + k] * inv
    return out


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


@njit(cache=True)
def cubic_spline_coefficients(x, y, start_slope, clamped):
    """scipy's `CubicSpline(x, y, axis=0, bc_type=...).c` (4, n - 1, 7) for y (n, 7): not-a-knot
    at both ends, or (clamped) first derivative start_slope (7,) at x[0] and not-a-knot at the
    end; scipy's own cases for n == 2 and n == 3 included. It exists because CubicSpline costs
    about 0.7 ms a call here, mostly input handling, and the re-planner builds PosePaths often.

    Like scipy, it solves the tridiagonal system for the knot slopes by LAPACK gtsv's
    elimination (partial pivoting: the not-a-knot rows are not diagonally dominant)."""
    n = x.shape[0]
    dx = x[1:] - x[:-1]
    slope = np.empty((n - 1, 7))
    for i in range(n - 1):
        for k in range(7):
            slope[i, k] = (y[i + 1, k] - y[i, k]) / dx[i]
    # row i: lo[i] s[i - 1] + di[i] s[i] + up[i] s[i + 1] = b[i]; up2 is the pivoting fill-in
    lo, di, up, up2 = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    b = np.empty((n, 7))
    for i in range(1, n - 1):
        lo[i], di[i], up[i] = dx[i], 2.0 * (dx[i - 1] + dx[i]), dx[i - 1]
        for k in range(7):
            b[i, k] = 3.0 * (dx[i] * slope[i - 1, k] + dx[i - 1] * slope[i, k])
    if n == 2:  # scipy: a not-a-knot end of one interval is the chord's slope
        di[0], di[1] = 1.0, 1.0
        for k in range(7):
            b[0, k] = start_slope[k] if clamped else slope[0, k]
            b[1, k] = slope[0, k]
    elif n == 3 and not clamped:  # scipy: the parabola through the three points
        di[0], up[0], lo[2], di[2] = 1.0, 1.0, 1.0, 1.0
        for k in range(7):
            b[0, k] = 2.0 * slope[0, k]
            b[2, k] = 2.0 * slope[1, k]
    else:
        if clamped:
            di[0] = 1.0
            for k in range(7):
                b[0, k] = start_slope[k]
        else:
            d = x[2] - x[0]
            di[0], up[0] = dx[1], d
            for k in range(7):
                b[0, k] = ((dx[0] + 2.0 * d) * dx[1] * slope[0, k] + dx[0] ** 2 * slope[1, k]) / d
        d = x[n - 1] - x[n - 3]
        h1, h2 = dx[n - 2], dx[n - 3]
        lo[n - 1], di[n - 1] = d, h2
        for k in range(7):
            b[n - 1, k] = (h1**2 * slope[n - 3, k] + (2.0 * d + h1) * h2 * slope[n - 2, k]) / d
    # forward elimination, swapping rows i and i + 1 when the sub-diagonal entry is larger
    for i in range(n - 1):
        if abs(di[i]) >= abs(lo[i + 1]):
            f = lo[i + 1] / di[i]
            di[i + 1] -= f * up[i]
            for k in range(7):
                b[i + 1, k] -= f * b[i, k]
        else:
            f = di[i] / lo[i + 1]
            di[i], lo[i + 1] = lo[i + 1], 0.0
            t = di[i + 1]
            di[i + 1] = up[i] - f * t
            up[i] = t
            up2[i] = up[i + 1]
            up[i + 1] = -f * up2[i]
            for k in range(7):
                t = b[i, k]
                b[i, k] = b[i + 1, k]
                b[i + 1, k] = t - f * b[i + 1, k]
    s = np.empty((n, 7))
    for i in range(n - 1, -1, -1):
        for k in range(7):
            acc = b[i, k]
            if i + 1 < n:
                acc -= up[i] * s[i + 1, k]
            if i + 2 < n:
                acc -= up2[i] * s[i + 2, k]
            s[i, k] = acc / di[i]
    # the Hermite cubics on the slopes, as scipy's CubicHermiteSpline
    c = np.empty((4, n - 1, 7))
    for i in range(n - 1):
        for k in range(7):
            t = (s[i, k] + s[i + 1, k] - 2.0 * slope[i, k]) / dx[i]
            c[0, i, k] = t / dx[i]
            c[1, i, k] = (slope[i, k] - s[i, k]) / dx[i] - t
            c[2, i, k] = s[i, k]
            c[3, i, k] = y[i, k]
    return c


@njit(cache=True)
def step_parts(p, q, small):
    """Per step between consecutive poses p (n, 3), q (n, 4): |dp|, and the two arguments of
    quat_angle's arctan2 for the rotation between them (|vec|, |w| of conj(q_i) q_i+1), with
    -1 for |vec| where |q_i| |q_i+1| <= small (quat_angle's NaN). In numpy's order of
    operations, so the results are bit for bit numpy's (numpy's own arctan2 differs from libm's
    in the last bit, so that is left to it: PosePath._scaled_steps)."""
    n = p.shape[0] - 1
    dp, vec, w = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        dx, dy, dz = p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1], p[i + 1, 2] - p[i, 2]
        dp[i] = math.sqrt(dx * dx + dy * dy + dz * dz)
        aw, ax, ay, az = q[i, 0], -q[i, 1], -q[i, 2], -q[i, 3]  # conj(q_i)
        bw, bx, by, bz = q[i + 1, 0], q[i + 1, 1], q[i + 1, 2], q[i + 1, 3]
        x = aw * bx + ax * bw + ay * bz - az * by
        y = aw * by - ax * bz + ay * bw + az * bx
        z = aw * bz + ax * by - ay * bx + az * bw
        w[i] = abs(aw * bw - ax * bx - ay * by - az * bz)
        vec[i] = math.sqrt(x * x + y * y + z * z)
        na = math.sqrt(aw * aw + ax * ax + ay * ay + az * az)
        nb = math.sqrt(bw * bw + bx * bx + by * by + bz * bz)
        if not na * nb > small:
            vec[i] = -1.0
    return dp, vec, w


@njit(cache=True, error_model="numpy")  # a zero quaternion gives NaN, as in numpy
def spline_poses(s, stops, brk, piece_iv, coef):
    """PosePath.poses: rows [p, q / |q|] (len(s), 7) of the spline at the scaled arc lengths s,
    each in the piece holding it (pieces end at `stops`, own the intervals piece_iv (k, 2) of
    the breaks `brk`; past the ends the end polynomials extrapolate). coef (m, 4, 7), highest
    power first. numpy's Horner sums and norm, in its order: the same values to the last bit."""
    n, last = s.shape[0], stops.shape[0] - 1
    out = np.empty((n, 7))
    for k in range(n):
        sk = s[k]
        piece = min(np.searchsorted(stops, sk, side="right"), last)
        i = np.searchsorted(brk, sk, side="right") - 1
        i = min(max(i, piece_iv[piece, 0]), piece_iv[piece, 1] - 1)
        x = sk - brk[i]
        for d in range(7):
            c0, c1, c2, c3 = coef[i, 0, d], coef[i, 1, d], coef[i, 2, d], coef[i, 3, d]
            out[k, d] = ((c0 * x + c1) * x + c2) * x + c3
        qw, qx, qy, qz = out[k, 3], out[k, 4], out[k, 5], out[k, 6]
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        for d in range(3, 7):
            out[k, d] /= norm
    return out


@njit(cache=True)
def _pose_tangent(coef, brk, lo, hi, s, v, w, dw):
    """The spline's value, first and second derivative rows v (3, 7) and omega_s, omega_s'
    (w, dw) at s, in the interval of [lo, hi) holding s (the end ones beyond); coef (m, 4, 7)
    as a PosePath holds it. Returns |Q|^2."""
    i = max(lo + np.searchsorted(brk[lo:hi], s, side="right") - 1, lo)
    _value_and_derivatives(coef.transpose(1, 0, 2), i, s - brk[i], v)
    return _angular(v, w, dw)


@njit(cache=True)
def _rotvec_between(v, n2, b, r):
    """r = the rotation vector of q * conj(b), q the unit quaternion of the value row v[0]
    (|Q|^2 = n2) and b unit (w first); the shorter way."""
    inv = 1.0 / math.sqrt(n2)
    aw, ax, ay, az = v[0, 3] * inv, v[0, 4] * inv, v[0, 5] * inv, v[0, 6] * inv
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    w = aw * bw + ax * bx + ay * by + az * bz
    x = -aw * bx + ax * bw - ay * bz + az * by
    y = -aw * by + ax * bz + ay * bw - az * bx
    z = -aw * bz - ax * by + ay * bx + az * bw
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 * math.atan2(n, w) / n if n > 1e-9 else 2.0 / max(w, 1e-300)
    r[0], r[1], r[2] = x * scale, y * scale, z * scale


@njit(cache=True)
def refine_projection(coef, brk, lo, hi, s, s_lo, s_hi, p, q, rho2, iterations):
    """PosePath's projection refined: Gauss-Newton on the scaled pose residual
    |p(s) - p|^2 + rho^2 |rotvec(q(s) q*)|^2 from s, within [s_lo, s_hi] and the intervals
    [lo, hi) of one piece. Returns (s, the squared scaled distance there)."""
    v = np.empty((3, 7))
    w = np.empty(3)
    dw = np.empty(3)
    r = np.empty(3)
    for _ in range(iterations):
        n2 = _pose_tangent(coef, brk, lo, hi, s, v, w, dw)
        _rotvec_between(v, n2, q, r)
        num = rho2 * (w[0] * r[0] + w[1] * r[1] + w[2] * r[2])
        den = rho2 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        for k in range(3):
            num += v[1, k] * (v[0, k] - p[k])
            den += v[1, k] * v[1, k]
        s_new = min(max(s - num / den, s_lo), s_hi)
        if abs(s_new - s) < 1e-12:
            break
        s = s_new
    n2 = _pose_tangent(coef, brk, lo, hi, s, v, w, dw)
    _rotvec_between(v, n2, q, r)
    d2 = (v[0, 0] - p[0]) ** 2 + (v[0, 1] - p[1]) ** 2 + (v[0, 2] - p[2]) ** 2
    return s, d2 + rho2 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2])


@njit(cache=True)
def window_min(a, end):
    """min(a[i : end[i] + 1]) for every i (end[i] >= i), NaN winning as in np.minimum: the
    speed cap over the braking look-ahead from each grid point. A plain double loop, since the
    windows are tens of points (a sparse table in numpy took 0.4 ms a re-planned path)."""
    n = a.shape[0]
    out = np.empty(n)
    for i in range(n):
        m = a[i]
        for j in range(i + 1, end[i] + 1):
            v = a[j]
            if v < m or v != v:
                m = v
        out[i] = m
    return out


@njit(cache=True)
def strictly_increasing(s):
    """np.all(s[1:] > s[:-1]) (False where a NaN is)."""
    for i in range(1, s.shape[0]):  # noqa: SIM110 (numba compiles loops, not generators)
        if not s[i] > s[i - 1]:
            return False
    return True


@njit(cache=True)
def first_nonfinite_row(a):
    """The index of the first row of a (n, m) holding a NaN or an inf, -1 if none."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not np.isfinite(a[i, j]):
                return i
    return -1


@njit(cache=True, error_model="numpy")  # a zero row gives NaN (and is reported), as in numpy
def unit_rows(q, tolerance):
    """(q with each row divided by its norm, the index of the first row whose norm is off 1 by
    more than `tolerance` or -1, that norm): np.linalg.norm(q, axis=1) and q / n[:, None] to the
    last bit, for finite rows of 4."""
    n = q.shape[0]
    out = np.empty_like(q)
    bad, bad_norm = -1, 1.0
    for i in range(n):
        s = q[i, 0] * q[i, 0] + q[i, 1] * q[i, 1]
        s = s + q[i, 2] * q[i, 2]
        s = s + q[i, 3] * q[i, 3]
        norm = math.sqrt(s)
        if bad < 0 and abs(norm - 1.0) > tolerance:
            bad, bad_norm = i, norm
        for j in range(4):
            out[i, j] = q[i, j] / norm
    return out, bad, bad_norm


@njit(cache=True, error_model="numpy")  # x / 0 is inf (or NaN), as in numpy
def speed_caps(sp, sw, cp, cw, v_lin, v_ang, an_lin, an_ang):
    """(n,) the path speed cap at each grid point: the smallest of v_lin, v_lin / |p'|,
    v_ang / |omega_s|, sqrt(an_lin / |p''|) and sqrt(an_ang / |omega_s'|), at least 1e-4; NaN
    winning as in np.minimum and np.maximum (PosePath._build_grid's numpy formula, bit for bit)."""
    n = sp.shape[0]
    out = np.empty(n)
    for k in range(n):
        a = v_lin / sp[k]
        b = v_ang / sw[k]
        c = np.sqrt(an_lin / cp[k])
        d = np.sqrt(an_ang / cw[k])
        if a != a or b != b or c != c or d != d or v_lin != v_lin:
            out[k] = np.nan
            continue
        m = min(v_lin, a, b, c, d)
        out[k] = m if m > 1e-4 else 1e-4
    return out


@njit(cache=True)
def lookahead_min(g, cap, lookahead):
    """(n,) the smallest cap from grid point i to the last grid point before the next point's
    s plus `lookahead` (g sorted; np.searchsorted(g, g[i + 1] + lookahead) clipped to the last
    point, then window_min): the cap over the braking distance ahead of each point."""
    n = g.shape[0]
    end = np.empty(n, dtype=np.int64)
    j = 0
    for i in range(n):
        v = (g[i + 1] if i < n - 1 else g[n - 1]) + lookahead
        while j < n and g[j] < v:
            j += 1
        end[i] = j if j < n - 1 else n - 1
    return window_min(cap, end)


@njit(cache=True)
def continuous_signs(q):
    """(N, 4): the rows of q with their signs flipped so that consecutive rows have a
    non-negative dot (controller.quaternion.quat_make_continuous: a row flips where the dot of
    the original rows q[i - 1] and q[i] is negative, counted along the sequence)."""
    out = q.copy()
    sign = 1.0
    for i in range(1, q.shape[0]):
        d = q[i, 0] * q[i - 1, 0] + q[i, 1] * q[i - 1, 1]
        d = d + q[i, 2] * q[i - 1, 2]
        d = d + q[i, 3] * q[i - 1, 3]
        if d < 0.0:
            sign = -sign
        for j in range(4):
            out[i, j] = q[i, j] * sign
    return out


@njit(cache=True)
def turn_rows(q, r, w):
    """(N, 4): each row q[i] turned by the share w[i] of the rotation vector r (world frame),
    exp(w[i] r) * q[i] (controller.quaternion's quat_from_rotvec and quat_multiply, the same
    series near zero); a row with w[i] == 0 is q[i] as it is."""
    out = q.copy()
    for i in range(q.shape[0]):
        if w[i] == 0.0:
            continue
        rx, ry, rz = w[i] * r[0], w[i] * r[1], w[i] * r[2]
        angle = math.sqrt(rx * rx + ry * ry + rz * rz)
        half = 0.5 * angle
        k = math.sin(half) / angle if angle > 1e-8 else 0.5 - angle * angle / 48.0
        aw, ax, ay, az = math.cos(half), rx * k, ry * k, rz * k
        bw, bx, by, bz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        out[i, 0] = aw * bw - ax * bx - ay * by - az * bz
        out[i, 1] = aw * bx + ax * bw + ay * bz - az * by
        out[i, 2] = aw * by - ax * bz + ay * bw + az * bx
        out[i, 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels now."""
    x = np.array([0.0, 1.0])
    cubic_spline_coefficients(x, np.zeros((2, 7)), np.zeros(7), False)
    cubic_spline_coefficients(x, np.zeros((2, 7)), np.zeros(7), True)
    window_min(np.zeros(2), np.array([1, 1]))
    step_parts(np.zeros((2, 3)), np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]), 1e-12)
    c = np.zeros((4, 1, 7))
    c[3, 0, 3] = 1.0
    spline_arc_length(x, c, np.zeros(1), np.ones(1), 1.0)
    spline_grid(x, c, 2)
    coef = np.ascontiguousarray(c.transpose(1, 0, 2))
    coef.flags.writeable = False  # as a PosePath holds it (numba types read-only arrays apart)
    spline_poses(np.zeros(1), np.ones(1), np.zeros(1), np.array([[0, 1]]), coef)
    pose_state(coef, 0, 0.0, 0.0, 0.0)
    line = coef.copy()
    line[0, 2, 0] = 1.0  # p_x = s: a unit tangent
    line.flags.writeable = False
    brk = np.zeros(1)
    brk.flags.writeable = False
    refine_projection(line, brk, 0, 1, 0.0, 0.0, 1.0, np.zeros(3), np.array([1.0, 0, 0, 0]), 1.0, 2)
    turn_rows(np.array([[1.0, 0, 0, 0]]), np.zeros(3), np.ones(1))
    continuous_signs(np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0]]))
    speed_caps(x, x, x, x, 1.0, 1.0, 1.0, 1.0)
    first_nonfinite_row(np.zeros((1, 3)))
    strictly_increasing(x)
    unit_rows(np.array([[1.0, 0, 0, 0]]), 1e-3)
    lookahead_min(x, x, 0.1)
