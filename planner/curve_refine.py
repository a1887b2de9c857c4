"""Refining a sampled latent curve into a discrete geodesic on the decoded field.

The graph's node path is only as good as the 8 directions of its grid allow: along a valley of
the metric that runs at a slant to the grid the path zig-zags out of it, and the search may keep
to another way that the grid follows better (grasp demo 6: the graph geodesic 24% longer than
the spline-energy one, and 5 node spacings to the side of the demo). So the smoothed curve is
then moved, with its end points fixed, to minimise the discrete energy of its samples

    E = sum_i a_i |dpos_i|^2 + |dori_i|^2,   dpos = (d mu, d sigma),  dori = (d m, d s),

a_i the obstacles' ambient factor at segment i's mean decoded position: the energy whose
minimisers are the geodesics traversed at constant speed (paper eq. 13, sampled densely instead
of through a spline's control points). Levenberg-Marquardt on all the samples at once: the
Gauss-Newton matrix of E is block tridiagonal (2 x 2 blocks, one per sample), solved by block
elimination in O(N), so the curve moves as a whole and not one sample at a time; the gradient is
exact, ambient factor included; a step is kept only where E falls and no sample enters a hard
obstacle's keep-out. The field, its derivatives and the solve are compiled (numba).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.decoded_field import _catmull_rom


@njit(cache=True)
def _catmull_rom_slope(t, out):
    """d/dt of the 4 Catmull-Rom tap weights at t (planner.decoded_field._catmull_rom)."""
    t2 = t * t
    out[0] = 0.5 * (4.0 * t - 3.0 * t2 - 1.0)
    out[1] = 0.5 * (9.0 * t2 - 10.0 * t)
    out[2] = 0.5 * (8.0 * t - 9.0 * t2 + 1.0)
    out[3] = 0.5 * (3.0 * t2 - 2.0 * t)


@njit(cache=True)
def _decode_with_jacobian(field, m, lo, scale, P, Q, z0, z1, f, jac, w):
    """f (C,): the decoder outputs (mu, sigma, m, s) interpolated at latent (z0, z1), and jac
    (C, 2) their derivatives in latent coordinates; w: (4, 4) scratch. A point off the box is
    clamped into it (grid coordinates in [0, m - 1]), as decode_on_field does."""
    C = field.shape[1]
    u0, u1 = (z0 - lo[0]) * scale[0], (z1 - lo[1]) * scale[1]
    u0, u1 = min(max(u0, 0.0), m - 1.0), min(max(u1, 0.0), m - 1.0)
    i, j = min(int(u0), m - 2), min(int(u1), m - 2)
    wi, wj, di, dj = w[0], w[1], w[2], w[3]
    _catmull_rom(u0 - i, wi)
    _catmull_rom(u1 - j, wj)
    _catmull_rom_slope(u0 - i, di)
    _catmull_rom_slope(u1 - j, dj)
    f[:] = 0.0
    jac[:] = 0.0
    for a in range(4):
        row = min(max(i - 1 + a, 0), m - 1) * m
        for c in range(4):
            k = row + min(max(j - 1 + c, 0), m - 1)
            wv, w0, w1 = wi[a] * wj[c], di[a] * wj[c], wi[a] * dj[c]
            for ch in range(C):
                v = field[k, ch]
                f[ch] += wv * v
                jac[ch, 0] += w0 * v
                jac[ch, 1] += w1 * v
    for ch in range(C):  # grid coordinates -> latent
        jac[ch, 0] *= scale[0]
        jac[ch, 1] *= scale[1]
    for ch in range(P, 2 * P):  # sigma = exp(log sigma)
        f[ch] = np.exp(f[ch])
        jac[ch, 0] *= f[ch]
        jac[ch, 1] *= f[ch]
    f[C - 1] = np.exp(f[C - 1])  # s = exp(log s)
    jac[C - 1, 0] *= f[C - 1]
    jac[C - 1, 1] *= f[C - 1]
    n = 0.0  # m = v / |v|: dm = (I - m m^T) dv / |v|
    for ch in range(2 * P, 2 * P + Q):
        n += f[ch] * f[ch]
    n = np.sqrt(n)
    for ch in range(2 * P, 2 * P + Q):
        f[ch] /= n
    for d in range(2):
        dot = 0.0
        for ch in range(2 * P, 2 * P + Q):
            dot += f[ch] * jac[ch, d]
        for ch in range(2 * P, 2 * P + Q):
            jac[ch, d] = (jac[ch, d] - f[ch] * dot) / n


@njit(cache=True)
def _factor(F, i, P, centres, sq, eta, grad_mid):
    """The ambient factor at the midpoint of the positions of samples i and i + 1 of F (N, C),
    and into grad_mid (P,) its gradient with respect to that midpoint."""
    a = 1.0
    grad_mid[:] = 0.0
    for k in range(len(eta)):
        d2 = 0.0
        for j in range(P):
            d = 0.5 * (F[i, j] + F[i + 1, j]) - centres[k, j]
            d2 += d * d
        e = eta[k] * np.exp(d2 * sq[k])
        a += e
        for j in range(P):
            grad_mid[j] += e * sq[k] * 2.0 * (0.5 * (F[i, j] + F[i + 1, j]) - centres[k, j])
    return a


@njit(cache=True)
def _evaluate(field, m, lo, scale, P, Q, z, sub, F, J, w):
    """F ((N - 1) sub + 1, C) and J (same, C, 2): the decodings and their Jacobians at the
    polyline z (N, 2) sampled `sub` times per segment (sample i sub + j at fraction j / sub of
    segment i)."""
    N = len(z)
    for i in range(N - 1):
        for j in range(sub):
            t = j / sub
            k = i * sub + j
            _decode_with_jacobian(field, m, lo, scale, P, Q, (1.0 - t) * z[i, 0] + t * z[i + 1, 0],
                                  (1.0 - t) * z[i, 1] + t * z[i + 1, 1], F[k], J[k], w)  # fmt: skip
    k = (N - 1) * sub
    _decode_with_jacobian(field, m, lo, scale, P, Q, z[N - 1, 0], z[N - 1, 1], F[k], J[k], w)


@njit(cache=True)
def _energy(F, P, sub, centres, sq, eta, grad_mid):
    """The discrete energy E of the decoded sub-samples F: sub x the sum over consecutive ones
    of a |dpos|^2 + |dori|^2 (each segment between two points of the polyline counts as one
    unit of the curve's parameter)."""
    total = 0.0
    for k in range(len(F) - 1):
        a = _factor(F, k, P, centres, sq, eta, grad_mid)
        pos, ori = 0.0, 0.0
        for ch in range(2 * P):
            pos += (F[k + 1, ch] - F[k, ch]) ** 2
        for ch in range(2 * P, F.shape[1]):
            ori += (F[k + 1, ch] - F[k, ch]) ** 2
        total += a * pos + ori
    return sub * total


@njit(cache=True)
def _enters_keep_out(F, P, centres, reach2):
    """Whether a decoded sample of F comes within sqrt(reach2[k]) of centre k."""
    for i in range(len(F)):
        for k in range(len(reach2)):
            d2 = 0.0
            for j in range(P):
                d2 += (F[i, j] - centres[k, j]) ** 2
            if d2 < reach2[k]:
                return True
    return False


@njit(cache=True)
def _normal_equations(F, J, N, sub, P, centres, sq, eta, diag, off, grad):
    """The gradient of E with respect to the polyline's points (grad (N, 2)) and its
    Gauss-Newton matrix: diagonal blocks diag (N, 2, 2) and the blocks off[i] coupling points i
    and i + 1 (N - 1, 2, 2). A sub-sample at fraction t of segment i moves by (1 - t) of point
    i's step and t of point i + 1's."""
    C = F.shape[1]
    diag[:] = 0.0
    off[:] = 0.0
    grad[:] = 0.0
    gm = np.empty(P)
    g0, g1 = np.empty(2), np.empty(2)
    for i in range(N - 1):
        for j in range(sub):
            ka, kb = i * sub + j, i * sub + j + 1
            ta, tb = j / sub, (j + 1) / sub
            a = _factor(F, ka, P, centres, sq, eta, gm)
            pos = 0.0
            for ch in range(2 * P):
                pos += (F[kb, ch] - F[ka, ch]) ** 2
            for ch in range(C):
                wt = 2.0 * sub * (a if ch < 2 * P else 1.0)
                d = F[kb, ch] - F[ka, ch]
                for r in range(2):
                    g0[r] = (1.0 - tb) * J[kb, ch, r] - (1.0 - ta) * J[ka, ch, r]
                    g1[r] = tb * J[kb, ch, r] - ta * J[ka, ch, r]
                for r in range(2):
                    grad[i, r] += wt * g0[r] * d
                    grad[i + 1, r] += wt * g1[r] * d
                    for c in range(2):
                        diag[i, r, c] += wt * g0[r] * g0[c]
                        diag[i + 1, r, c] += wt * g1[r] * g1[c]
                        off[i, r, c] += wt * g0[r] * g1[c]
            for jj in range(P):  # the factor's own dependence, through the midpoint
                for r in range(2):
                    m0 = 0.5 * ((1.0 - ta) * J[ka, jj, r] + (1.0 - tb) * J[kb, jj, r])
                    m1 = 0.5 * (ta * J[ka, jj, r] + tb * J[kb, jj, r])
                    grad[i, r] += sub * pos * gm[jj] * m0
                    grad[i + 1, r] += sub * pos * gm[jj] * m1


@njit(cache=True)
def _solve_step(diag, off, grad, lam, step):
    """step (N, 2): the solution of (H + lam diag(H)) step = -grad over the inner points (the
    first and last stay fixed), H block tridiagonal (diag, off); block Thomas algorithm."""
    N = len(diag)
    step[:] = 0.0
    n = N - 2  # unknowns: points 1 .. N - 2
    cp = np.zeros((max(n, 1), 2, 2))  # the eliminated upper blocks
    dp = np.zeros((max(n, 1), 2))
    for k in range(n):
        i = k + 1
        b00 = diag[i, 0, 0] * (1.0 + lam) + 1e-12
        b01 = diag[i, 0, 1]
        b10 = diag[i, 1, 0]
        b11 = diag[i, 1, 1] * (1.0 + lam) + 1e-12
        r0, r1 = -grad[i, 0], -grad[i, 1]
        if k > 0:  # B - A C'_{k-1}, r - A d'_{k-1}, A = off[i - 1]^T (points i - 1, i)
            a00, a01 = off[i - 1, 0, 0], off[i - 1, 1, 0]
            a10, a11 = off[i - 1, 0, 1], off[i - 1, 1, 1]
            b00 -= a00 * cp[k - 1, 0, 0] + a01 * cp[k - 1, 1, 0]
            b01 -= a00 * cp[k - 1, 0, 1] + a01 * cp[k - 1, 1, 1]
            b10 -= a10 * cp[k - 1, 0, 0] + a11 * cp[k - 1, 1, 0]
            b11 -= a10 * cp[k - 1, 0, 1] + a11 * cp[k - 1, 1, 1]
            r0 -= a00 * dp[k - 1, 0] + a01 * dp[k - 1, 1]
            r1 -= a10 * dp[k - 1, 0] + a11 * dp[k - 1, 1]
        det = b00 * b11 - b01 * b10
        i00, i01, i10, i11 = b11 / det, -b01 / det, -b10 / det, b00 / det
        if k < n - 1:  # C'_k = B'^-1 off[i] (points i, i + 1)
            for c in range(2):
                cp[k, 0, c] = i00 * off[i, 0, c] + i01 * off[i, 1, c]
                cp[k, 1, c] = i10 * off[i, 0, c] + i11 * off[i, 1, c]
        dp[k, 0] = i00 * r0 + i01 * r1
        dp[k, 1] = i10 * r0 + i11 * r1
    for k in range(n - 1, -1, -1):
        x0, x1 = dp[k, 0], dp[k, 1]
        if k < n - 1:
            x0 -= cp[k, 0, 0] * step[k + 2, 0] + cp[k, 0, 1] * step[k + 2, 1]
            x1 -= cp[k, 1, 0] * step[k + 2, 0] + cp[k, 1, 1] * step[k + 2, 1]
        step[k + 1, 0], step[k + 1, 1] = x0, x1


@njit(cache=True)
def refine_curve(field, m, lo, scale, P, Q, z, sub, box_lo, box_hi, centres, sq, eta, reach2,
                 iterations, tolerance):  # fmt: skip
    """(refined polyline (N, 2), energy before, energy after, steps kept): the points z (N, 2)
    moved, end points fixed, to lower the discrete energy E (module docstring) of the polyline
    sampled `sub` times per segment, decoded on the field (as planner.decoded_field's
    decode_on_field) with the spheres (centres (K, P), sq = -1 / (2 w^2), w the bump's width
    (planner.ambient), eta); a step is kept only where E falls and no sample comes within
    sqrt(reach2[k]) of centre k; inner points stay in [box_lo, box_hi]. Stops after `iterations`
    tries, or once a kept step lowers E by less than `tolerance` x E."""
    N, C = len(z), field.shape[1]
    S = (N - 1) * sub + 1
    cur, trial = z.copy(), z.copy()
    F, J = np.empty((S, C)), np.empty((S, C, 2))
    Ft, Jt = np.empty((S, C)), np.empty((S, C, 2))
    diag, off = np.empty((N, 2, 2)), np.empty((max(N - 1, 1), 2, 2))
    grad, step = np.empty((N, 2)), np.empty((N, 2))
    w = np.empty((4, 4))
    gm = np.empty(P)
    _evaluate(field, m, lo, scale, P, Q, cur, sub, F, J, w)
    e0 = _energy(F, P, sub, centres, sq, eta, gm)
    e, lam, kept = e0, 1e-3, 0
    if N < 3:
        return cur, e0, e0, 0
    stale = True  # the normal equations are not yet those of `cur` (a rejected step keeps them)
    for _ in range(iterations):
        if stale:
            _normal_equations(F, J, N, sub, P, centres, sq, eta, diag, off, grad)
            stale = False
        _solve_step(diag, off, grad, lam, step)
        if not np.all(np.isfinite(step)):  # a singular block: damp harder
            lam *= 8.0
            if lam > 1e6:
                break
            continue
        for i in range(1, N - 1):
            for d in range(2):
                trial[i, d] = min(max(cur[i, d] + step[i, d], box_lo[d]), box_hi[d])
        _evaluate(field, m, lo, scale, P, Q, trial, sub, Ft, Jt, w)
        et = _energy(Ft, P, sub, centres, sq, eta, gm)
        if et < e and not _enters_keep_out(Ft, P, centres, reach2):
            done = e - et < tolerance * e
            cur, trial, F, Ft, J, Jt = trial, cur, Ft, F, Jt, J  # the trial's become current
            e, lam, kept = et, max(lam / 3.0, 1e-7), kept + 1
            stale = True
            if done:
                break
        else:
            lam *= 8.0
            if lam > 1e6:
                break
    return cur, e0, e, kept
