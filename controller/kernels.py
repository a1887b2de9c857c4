"""Compiled (numba) arithmetic of the control step: the impedance law, the distance-barrier rows
and the QP objective. Each kernel is the formula its caller documents, written as one compiled
function so that the 1 kHz step pays one call instead of dozens of small numpy operations.
Compiled once per machine and cached next to this file (numba `cache=True`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cholesky(A, L):
    """L (lower) with L L^T = A, A symmetric positive definite (n, n)."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
        for i in range(j):
            L[i, j] = 0.0


@njit(cache=True)
def _cholesky_solve(L, B):
    """B <- A^-1 B in place, L L^T = A (columns of B solved one by one)."""
    n = L.shape[0]
    for c in range(B.shape[1]):
        for i in range(n):  # L y = b
            s = B[i, c]
            for k in range(i):
                s -= L[i, k] * B[k, c]
            B[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):  # L^T x = y
            s = B[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * B[k, c]
            B[i, c] = s / L[i, i]


@njit(cache=True)
def _matmul(A, B, out):
    """out = A B (A, B may be transposed views), in loops: no temporaries."""
    for i in range(A.shape[0]):
        for k in range(B.shape[1]):
            s = 0.0
            for j in range(A.shape[1]):
                s += A[i, j] * B[j, k]
            out[i, k] = s


@njit(cache=True)
def impedance_torque(J, M, nle, q, dq, e, v_d, a_d, K, zeta, Kn, Dn, posture, damping):
    """tau = J^T (K e + D (v_d - v) + Lambda a_d) + N^T tau_posture + nle (docs/design.md 5).

    Lambda = (J M^-1 J^T + damping I)^-1, N^T = I - J^T Lambda J M^-1, and per task axis
    D = 2 zeta sqrt(K Lambda_ii): critically damped for the arm's own task-space inertia.
    M^-1 J^T and Lambda come from Cholesky factors (M and J M^-1 J^T + damping I are positive
    definite), in loops: no temporaries for 7 x 7 algebra. Returns (tau, J^T Lambda J).
    """
    m, n = J.shape
    L = np.empty((n, n))
    _cholesky(M, L)
    X = np.ascontiguousarray(J.T)  # M^-1 J^T once solved; X^T = J M^-1
    _cholesky_solve(L, X)
    A = np.empty((m, m))  # J M^-1 J^T + damping I
    _matmul(J, X, A)
    for a in range(m):
        A[a, a] += damping
    La = np.empty((m, m))
    _cholesky(A, La)
    Lam = np.zeros((m, m))
    for a in range(m):
        Lam[a, a] = 1.0
    _cholesky_solve(La, Lam)
    # the task-space wrench
    w = np.empty(m)
    for a in range(m):
        v = 0.0
        for i in range(n):
            v += J[a, i] * dq[i]
        la = 0.0
        for b in range(m):
            la += Lam[a, b] * a_d[b]
        D = 2.0 * zeta * np.sqrt(K[a] * Lam[a, a])
        w[a] = K[a] * e[a] + D * (v_d[a] - v) + la
    # the posture spring in the null space: tau_p - J^T Lambda (J M^-1 tau_p)
    tp = np.empty(n)
    for i in range(n):
        tp[i] = Kn * (posture[i] - q[i]) - Dn * dq[i]
    y = np.empty((m, 1))  # J M^-1 tau_p
    _matmul(X.T, tp.reshape(n, 1), y)
    ly = np.empty((m, 1))
    _matmul(Lam, y, ly)
    tau = np.empty(n)
    for i in range(n):
        s = nle[i] + tp[i]
        for a in range(m):
            s += J[a, i] * (w[a] - ly[a, 0])
        tau[i] = s
    LJ = np.empty((m, n))  # Lambda J
    _matmul(Lam, J, LJ)
    metric = np.empty((n, n))  # J^T Lambda J
    _matmul(J.T, LJ, metric)
    return tau, metric


@njit(cache=True)
def rotation_log(E, out):
    """The rotation vector log(E) of a rotation matrix E (angle in [0, pi]) into out[0:3]:
    theta / (2 sin theta) vee(E - E^T), theta = acos((tr E - 1) / 2), with the series
    1 + theta^2 / 6 for theta / sin theta near 0; near pi, from E's quaternion (w >= 0, the
    largest of w, x, y, z found first), where vee(E - E^T) vanishes. pinocchio.log3's result."""
    tr = E[0, 0] + E[1, 1] + E[2, 2]
    c = min(max(0.5 * (tr - 1.0), -1.0), 1.0)
    theta = np.arccos(c)
    if theta < np.pi - 1e-2:
        t = 1.0 + theta * theta / 6.0 if theta < 1e-4 else theta / np.sin(theta)
        out[0] = 0.5 * t * (E[2, 1] - E[1, 2])
        out[1] = 0.5 * t * (E[0, 2] - E[2, 0])
        out[2] = 0.5 * t * (E[1, 0] - E[0, 1])
        return
    # near pi: the axis from the largest diagonal entry (Shepperd), the angle from atan2
    if E[0, 0] >= E[1, 1] and E[0, 0] >= E[2, 2]:
        x = 0.5 * np.sqrt(max(1.0 + E[0, 0] - E[1, 1] - E[2, 2], 0.0))
        y, z, w = (E[0, 1] + E[1, 0]) / (4 * x), (E[0, 2] + E[2, 0]) / (4 * x), \
            (E[2, 1] - E[1, 2]) / (4 * x)
    elif E[1, 1] >= E[2, 2]:
        y = 0.5 * np.sqrt(max(1.0 - E[0, 0] + E[1, 1] - E[2, 2], 0.0))
        x, z, w = (E[0, 1] + E[1, 0]) / (4 * y), (E[1, 2] + E[2, 1]) / (4 * y), \
            (E[0, 2] - E[2, 0]) / (4 * y)
    else:
        z = 0.5 * np.sqrt(max(1.0 - E[0, 0] - E[1, 1] + E[2, 2], 0.0))
        x, y, w = (E[0, 2] + E[2, 0]) / (4 * z), (E[1, 2] + E[2, 1]) / (4 * z), \
            (E[1, 0] - E[0, 1]) / (4 * z)
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    n = np.sqrt(x * x + y * y + z * z)
    k = 2.0 * np.arctan2(n, w) / n
    out[0], out[1], out[2] = k * x, k * y, k * z


@njit(cache=True)
def impedance_step(J, M, nle, q, dq, p, R, p_d, quat_d, v_d, w_d, a_d, al_d, K, zeta, Kn, Dn,
                   posture, damping, error, task_metric):  # fmt: skip
    """impedance_torque towards the commanded pose (p_d, unit quaternion quat_d (w, x, y, z)),
    twist (v_d, w_d) and acceleration (a_d, al_d): the pose error e = [p_d - p; log(R_d R^T)]
    into `error`, J^T Lambda J into `task_metric`; returns tau."""
    w, x, y, z = quat_d[0], quat_d[1], quat_d[2], quat_d[3]
    Rd = np.empty((3, 3))
    Rd[0, 0], Rd[0, 1], Rd[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    Rd[1, 0], Rd[1, 1], Rd[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    Rd[2, 0], Rd[2, 1], Rd[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    E = Rd @ R.T
    for i in range(3):
        error[i] = p_d[i] - p[i]
    rot = np.empty(3)
    rotation_log(E, rot)
    vel, acc = np.empty(6), np.empty(6)
    for i in range(3):
        error[3 + i] = rot[i]
        vel[i], vel[3 + i] = v_d[i], w_d[i]
        acc[i], acc[3 + i] = a_d[i], al_d[i]
    tau, metric = impedance_torque(J, M, nle, q, dq, error, vel, acc, K, zeta, Kn, Dn, posture,
                                   damping)  # fmt: skip
    task_metric[:, :] = metric
    return tau


@njit(cache=True)
def _barrier_row(J, dJ, dq, ncols, px, py, pz, nx, ny, nz, v_obs, a_obs, dist, margin, k1, k2,
                 G, row):  # fmt: skip
    """Row `row` of G (its first ncols columns; the rest zeroed) and the lower bound of
    d'' + k1 d' + k2 (d - margin) >= 0 for one link point p, normal n (see distance_rows)."""
    d_dot, n_drift = _barrier_terms(J, dJ, dq, ncols, px, py, pz, nx, ny, nz, v_obs, a_obs, G,
                                    row)  # fmt: skip
    return -n_drift - k1 * d_dot - k2 * (dist - margin)


@njit(cache=True)
def _barrier_terms(J, dJ, dq, ncols, px, py, pz, nx, ny, nz, v_obs, a_obs, G, row):
    """Row `row` of G = n^T J_p (its first ncols columns; the rest zeroed), and (d', the drift
    n^T (a_p(ddq = 0) - a_obs)) for one link point p, normal n (see distance_rows)."""
    cx, cy, cz = py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx  # p x n
    v0 = v1 = v2 = w0 = w1 = w2 = a0 = a1 = a2 = b0 = b1 = b2 = 0.0
    for k in range(ncols):
        G[row, k] = (
            nx * J[0, k] + ny * J[1, k] + nz * J[2, k]
            + cx * J[3, k] + cy * J[4, k] + cz * J[5, k]
        )  # fmt: skip
        dqk = dq[k]
        v0 += J[0, k] * dqk
        v1 += J[1, k] * dqk
        v2 += J[2, k] * dqk
        w0 += J[3, k] * dqk
        w1 += J[4, k] * dqk
        w2 += J[5, k] * dqk
        a0 += dJ[0, k] * dqk
        a1 += dJ[1, k] * dqk
        a2 += dJ[2, k] * dqk
        b0 += dJ[3, k] * dqk
        b1 += dJ[4, k] * dqk
        b2 += dJ[5, k] * dqk
    for k in range(ncols, G.shape[1]):
        G[row, k] = 0.0
    vp0 = v0 + w1 * pz - w2 * py
    vp1 = v1 + w2 * px - w0 * pz
    vp2 = v2 + w0 * py - w1 * px
    ap0 = a0 + b1 * pz - b2 * py + w1 * vp2 - w2 * vp1
    ap1 = a1 + b2 * px - b0 * pz + w2 * vp0 - w0 * vp2
    ap2 = a2 + b0 * py - b1 * px + w0 * vp1 - w1 * vp0
    d_dot = nx * (vp0 - v_obs[0]) + ny * (vp1 - v_obs[1]) + nz * (vp2 - v_obs[2])
    n_drift = nx * (ap0 - a_obs[0]) + ny * (ap1 - a_obs[1]) + nz * (ap2 - a_obs[2])
    return d_dot, n_drift


@njit(cache=True)
def distance_rows(J, dJ, dq, ncols, p, n, v_obs, a_obs, dist, margin, k1, k2):
    """Rows of d'' + k1 d' + k2 (d - margin) >= 0 for each link-obstacle pair, as G ddq >= lower.

    J, dJ: Pinocchio's world-frame joint Jacobians and their time derivative (6, nv); pair j's
    link is moved by the first ncols[j] joints; p[j] its nearest point (world), n[j] the unit
    normal from the obstacle to it. With v_O = Jv dq, w = Jw dq:
    v_p = v_O + w x p,  J_p = Jv - [p]x Jw  (so n^T J_p = n^T Jv + (p x n)^T Jw),
    a_p(ddq = 0) = dJv dq + (dJw dq) x p + w x v_p,
    d' = n.(v_p - v_obs),  d'' ~ n^T J_p ddq + n.a_p - n.a_obs.
    """
    m = n.shape[0]
    G = np.zeros((m, J.shape[1]))
    lower = np.zeros(m)
    for j in range(m):
        lower[j] = _barrier_row(J, dJ, dq, ncols[j], p[j, 0], p[j, 1], p[j, 2], n[j, 0],
                                n[j, 1], n[j, 2], v_obs[j], a_obs[j], dist[j], margin, k1, k2,
                                G, j)  # fmt: skip
    return G, lower


@njit(cache=True)
def distance_rows_into(J, dJ, dq, joint_count, caps, obst, p, n, v_obs, a_obs, dist, margin,
                       k1, k2, C, lo, hi, r):  # fmt: skip
    """distance_rows written into rows r.. of (C, lo, hi) (hi = +1e20: no upper bound), pair j
    being capsule caps[j] (moved by its first joint_count[caps[j]] joints) and obstacle
    obst[j] (v_obs, a_obs: every obstacle's). Returns the rows written, or -1 (nothing
    written) if they do not fit."""
    m = caps.shape[0]
    if r + m > C.shape[0]:
        return -1
    for j in range(m):
        k = obst[j]
        lo[r + j] = _barrier_row(J, dJ, dq, joint_count[caps[j]], p[j, 0], p[j, 1], p[j, 2],
                                 n[j, 0], n[j, 1], n[j, 2], v_obs[k], a_obs[k], dist[j], margin,
                                 k1, k2, C, r + j)  # fmt: skip
        hi[r + j] = 1e20
    return m


@njit(cache=True)
def _window(tau_max, step, tau_prev):
    """One joint's reachable torques: |tau| <= tau_max and |tau - tau_prev| <= step, never
    empty. Returns (lower, upper)."""
    lo = max(-tau_max, tau_prev - step)
    return lo, max(min(tau_max, tau_prev + step), lo)


@njit(cache=True)
def torque_window(tau_max, step, tau_prev):
    """The torques reachable this step: |tau| <= tau_max and |tau - tau_prev| <= step, each
    joint's window never empty. Returns (lower, upper)."""
    n = tau_max.shape[0]
    lo = np.empty(n)
    hi = np.empty(n)
    for i in range(n):
        lo[i], hi[i] = _window(tau_max[i], step, tau_prev[i])
    return lo, hi


@njit(cache=True)
def limit_barrier_into(lo, hi, q, dq, k1, k2, l_box, u_box):
    """Bounds on ddq of the second-order joint-limit barrier, k2 (lo - q) - k1 dq <= ddq <=
    k2 (hi - q) - k1 dq, intersected into (l_box, u_box)."""
    for i in range(q.shape[0]):
        l_box[i] = max(l_box[i], k2 * (lo[i] - q[i]) - k1 * dq[i])
        u_box[i] = min(u_box[i], k2 * (hi[i] - q[i]) - k1 * dq[i])


@njit(cache=True)
def velocity_barrier_into(v, dq, gain, M, rate, l_box, u_box):
    """Bounds on ddq of the velocity barrier, intersected into (l_box, u_box): gain (-v - dq)
    <= ddq <= gain (v - dq), and, since the torque changes by at most `rate` (Nm/s), each
    joint's acceleration only as large as it can still take back before its limit:
    |ddq_i| <= sqrt(2 j_i (v_i -+ dq_i)). j_i = c / r_i, r_i the sum of |M_ki| over k, is a
    jerk every joint can have at once: c is the largest with sum_i |M_ki| j_i <= rate for
    every k (gravity's and Coriolis' own change aside)."""
    n = dq.shape[0]
    r = np.empty(n)
    for i in range(n):
        r[i] = 0.0
        for k in range(n):
            r[i] += abs(M[k, i])
        r[i] = max(r[i], 1e-9)
    worst = 0.0
    for k in range(n):
        t = 0.0
        for i in range(n):
            t += abs(M[k, i]) / r[i]
        worst = max(worst, t)
    c = rate / max(worst, 1e-9)
    for i in range(n):
        jerk = c / r[i]
        room_up = v[i] - dq[i]
        room_down = v[i] + dq[i]
        upper = gain * room_up
        if room_up > 0.0:
            upper = min(upper, np.sqrt(2.0 * jerk * room_up))
        lower = -gain * room_down
        if room_down > 0.0:
            lower = max(lower, -np.sqrt(2.0 * jerk * room_down))
        l_box[i] = max(l_box[i], lower)
        u_box[i] = min(u_box[i], upper)


@njit(cache=True)
def broad_phase(a, b, cap_radius, centre, obs_radius, influence, max_pairs, per_obstacle):
    """Capsule-sphere pairs to hand to FCL, closest first: for each obstacle its `per_obstacle`
    closest capsules closer than `influence`, at most `max_pairs` in all; the single closest
    pair when none is that close (so that the clearance is always measured).

    The surface distance |p - closest point of segment a-b| - r_capsule - r_sphere is exact.
    Returns (capsule index, obstacle index, that distance).
    """
    nc, no = a.shape[0], centre.shape[0]
    d = np.empty((nc, no))
    for i in range(nc):
        ax, ay, az = a[i, 0], a[i, 1], a[i, 2]
        ux, uy, uz = b[i, 0] - ax, b[i, 1] - ay, b[i, 2] - az
        ll = max(ux * ux + uy * uy + uz * uz, 1e-12)
        for k in range(no):
            px, py, pz = centre[k, 0] - ax, centre[k, 1] - ay, centre[k, 2] - az
            t = min(max((px * ux + py * uy + pz * uz) / ll, 0.0), 1.0)
            dx, dy, dz = px - t * ux, py - t * uy, pz - t * uz
            d[i, k] = np.sqrt(dx * dx + dy * dy + dz * dz) - cap_radius[i] - obs_radius[k]
    keep = np.zeros((nc, no), dtype=np.bool_)
    for k in range(no):
        order = np.argsort(d[:, k])
        for j in range(min(per_obstacle, nc)):
            if d[order[j], k] < influence:
                keep[order[j], k] = True
    flat = np.argsort(d.ravel())
    caps = np.empty(max_pairs, dtype=np.int64)
    obst = np.empty(max_pairs, dtype=np.int64)
    dist = np.empty(max_pairs)
    m = 0
    for f in flat:
        i, k = f // no, f % no
        if keep[i, k] and m < max_pairs:
            caps[m], obst[m], dist[m] = i, k, d[i, k]
            m += 1
    if m == 0:
        i, k = flat[0] // no, flat[0] % no
        caps[0], obst[0], dist[0] = i, k, d[i, k]
        m = 1
    return caps[:m], obst[:m], dist[:m]


@njit(cache=True)
def capsule_ends(frames, frame_ids, a_local, b_local, local_rot):
    """World ends and axis frames of the capsules: for capsule k on frame f = frame_ids[k]
    with placement frames[f] = (R column-major, t), a = R a_local + t, b = R b_local + t and
    R local_rot[k]. Returns (a, b, rotation)."""
    nc = a_local.shape[0]
    a = np.empty((nc, 3))
    b = np.empty((nc, 3))
    rot = np.empty((nc, 3, 3))
    for k in range(nc):
        f = frames[frame_ids[k]]
        for i in range(3):
            sa = 0.0
            sb = 0.0
            for j in range(3):
                sa += f[3 * j + i] * a_local[k, j]
                sb += f[3 * j + i] * b_local[k, j]
            a[k, i] = sa + f[9 + i]
            b[k, i] = sb + f[9 + i]
            for m in range(3):
                s = 0.0
                for j in range(3):
                    s += f[3 * j + i] * local_rot[k, j, m]
                rot[k, i, m] = s
    return a, b, rot


@njit(cache=True)
def pair_geometry(a, b, cap_radius, centre, obs_radius, caps, obst):
    """Each pair's surface distance, the nearest point on the capsule and the unit normal from
    the sphere to it, in closed form: with c the point of segment a-b closest to the sphere's
    centre o, n = (c - o) / |c - o|, d = |c - o| - r_capsule - r_sphere and the link point
    c - r_capsule n (the formula FCL evaluates for a sphere and a capsule apart). A centre on
    the segment has no direction: n is then any unit vector normal to the axis.
    Returns (distance, link point, normal)."""
    m = caps.shape[0]
    dist = np.empty(m)
    point = np.empty((m, 3))
    normal = np.empty((m, 3))
    for j in range(m):
        i, k = caps[j], obst[j]
        ax, ay, az = a[i, 0], a[i, 1], a[i, 2]
        ux, uy, uz = b[i, 0] - ax, b[i, 1] - ay, b[i, 2] - az
        ll = max(ux * ux + uy * uy + uz * uz, 1e-12)
        px, py, pz = centre[k, 0] - ax, centre[k, 1] - ay, centre[k, 2] - az
        t = min(max((px * ux + py * uy + pz * uz) / ll, 0.0), 1.0)
        nx, ny, nz = t * ux - px, t * uy - py, t * uz - pz  # c - o
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        if norm < 1e-12:  # the centre on the axis: a direction normal to it
            if abs(ux) < 0.9 * np.sqrt(ll):
                nx, ny, nz = 0.0, -uz, uy
            else:
                nx, ny, nz = uz, 0.0, -ux
            norm = max(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-12)
        nx, ny, nz = nx / norm, ny / norm, nz / norm
        r = cap_radius[i]
        dist[j] = norm - r - obs_radius[k]
        point[j, 0] = ax + t * ux - r * nx
        point[j, 1] = ay + t * uy - r * ny
        point[j, 2] = az + t * uz - r * nz
        normal[j, 0], normal[j, 1], normal[j, 2] = nx, ny, nz
    return dist, point, normal


@njit(cache=True)
def near_pairs(a, b, cap_radius, centre, obs_radius, influence, max_pairs, per_obstacle):
    """broad_phase's pairs and their pair_geometry in one call: (capsule, obstacle, distance,
    link point, normal), closest first."""
    caps, obst, _ = broad_phase(a, b, cap_radius, centre, obs_radius, influence, max_pairs,
                                per_obstacle)  # fmt: skip
    dist, point, normal = pair_geometry(a, b, cap_radius, centre, obs_radius, caps, obst)
    return caps, obst, dist, point, normal


@njit(cache=True)
def table_distances(a, b, caps, radius, height, point, dist):
    """Each listed capsule's height above the plane z = height (a, b, radius: all capsules;
    caps: the listed ones): the lower end of its axis (into `point`) and
    min(a_z, b_z) - r - height (into `dist`), in the order of `caps`. Returns the smallest."""
    smallest = np.inf
    for j in range(caps.shape[0]):
        i = caps[j]
        low = a[i] if a[i, 2] <= b[i, 2] else b[i]
        point[j, 0], point[j, 1], point[j, 2] = low[0], low[1], low[2]
        dist[j] = low[2] - radius[i] - height
        smallest = min(smallest, dist[j])
    return smallest


@njit(cache=True)
def braking_speed(gap, deceleration, delay):
    """The fastest a point `gap` metres short of where it must stop may approach it and still
    stop there: braking at `deceleration` after `delay` seconds, sqrt(2 a h + (a t)^2) - a t;
    inf with no deceleration given (0)."""
    if deceleration <= 0.0:
        return np.inf
    at = deceleration * delay
    return np.sqrt(2.0 * deceleration * max(gap, 0.0) + at * at) - at


@njit(cache=True)
def table_rows_into(J, dJ, dq, ncols, point, dist, influence, params, k1, k2, C, lo, hi, r):
    """distance_rows for the capsules closer than `influence` to the table (normal +z, the plane
    still), from table_distances' points and distances, written into rows r.. of (C, lo, hi),
    each with a braking bound beside the barrier: params = (margin, deceleration, delay, gain),
    and the row holds d'' >= gain (-v_b - d') as well, v_b = braking_speed(d - margin): a
    first-order barrier on d' >= -v_b that leaves out v_b's own rate, so a link nears the table
    at up to about 1.4 v_b close to it, never faster than it can stop above the margin (the
    second-order barrier alone let a hand, pushed away from a sphere above it, near the table
    at 1 m/s from 8 cm, where the torque-rate limit could not stop it). Rows begin at the
    influence distance, where v_b is 0.66 m/s: a link arriving faster is braked from there (the
    QP's fallback if it cannot). Returns the rows written, or -1 (nothing written) if they do
    not fit."""
    m = 0
    for j in range(dist.shape[0]):
        m += dist[j] < influence
    if r + m > C.shape[0]:
        return -1
    still = np.zeros(3)
    margin, deceleration, delay, gain = params[0], params[1], params[2], params[3]
    row = r
    for j in range(dist.shape[0]):
        if dist[j] < influence:
            d_dot, n_drift = _barrier_terms(J, dJ, dq, ncols[j], point[j, 0], point[j, 1],
                                            point[j, 2], 0.0, 0.0, 1.0, still, still, C, row)
            barrier = -n_drift - k1 * d_dot - k2 * (dist[j] - margin)
            brake = gain * (-braking_speed(dist[j] - margin, deceleration, delay) - d_dot) - n_drift
            lo[row] = max(barrier, brake)
            hi[row] = 1e20
            row += 1
    return m


@njit(cache=True)
def torque_rows_into(M, nle, tau_max, step, tau_prev, C, lo, hi, r):
    """The torque window (torque_window) as rows r..r+n of (C, lo, hi): lower - nle <= M ddq <=
    upper - nle. Returns n, or -1 (nothing written) if they do not fit."""
    n = M.shape[0]
    if r + n > C.shape[0]:
        return -1
    for i in range(n):
        low, up = _window(tau_max[i], step, tau_prev[i])
        for k in range(n):
            C[r + i, k] = M[i, k]
        lo[r + i] = low - nle[i]
        hi[r + i] = up - nle[i]
    return n


@njit(cache=True)
def free_rows(C, lo, hi, start, stop):
    """Rows start..stop of (C, lo, hi) made free: zero, -1e20 <= 0 <= 1e20."""
    for i in range(start, stop):
        for k in range(C.shape[1]):
            C[i, k] = 0.0
        lo[i] = -1e20
        hi[i] = 1e20


@njit(cache=True)
def settle_box(l_box, u_box):
    """Conflicting bounds (a state already past a barrier) both moved to their midpoint."""
    for i in range(l_box.shape[0]):
        if l_box[i] > u_box[i]:
            mid = 0.5 * (l_box[i] + u_box[i])
            l_box[i] = mid
            u_box[i] = mid


@njit(cache=True)
def qp_objective_into(M, task_metric, weight, tau_free, H, g):
    """H = M + w J^T Lambda J and g = -H M^-1 tau_free (see controller.safety_qp), written
    into H and g."""
    ddq = np.linalg.solve(M, tau_free)
    n = M.shape[0]
    for i in range(n):
        for k in range(n):
            H[i, k] = M[i, k] + weight * task_metric[i, k]
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += H[i, k] * ddq[k]
        g[i] = -s


@njit(cache=True)
def fill_problem(M, nle, q, dq, J, dJ, tau_prev, tau_imp, task_metric, weight, tau_max,
                 torque_step, pos_lo, pos_hi, pos_k1, pos_k2, vel, vel_gain, torque_rate,
                 joint_count, caps, obst, point, normal, dist, v_obs, a_obs, margin, k1, k2,
                 table_ncols, table_point, table_dist, table_influence, table_params, H, g, C,
                 lo, hi, l_box, u_box, rows_used, out):  # fmt: skip
    """The safety QP of one step in one call, for the controller's own constraints in their
    order (controller.safety_qp): the box of the joint-limit and velocity barriers
    (limit_barrier_into, velocity_barrier_into, settle_box), the torque window's rows, the
    obstacle pairs' rows (distance_rows_into; none without pairs), the table's
    (table_rows_into; table_ncols empty: no table), the rows used last step and not now freed,
    and the objective (qp_objective_into; weight 0: H = M, g = nle - tau_imp). Writes
    (distance rows, table rows, rows in all) into out[0:3]; returns False (out unset) if the
    rows do not fit."""
    for i in range(l_box.shape[0]):
        l_box[i] = -1e20
        u_box[i] = 1e20
    limit_barrier_into(pos_lo, pos_hi, q, dq, pos_k1, pos_k2, l_box, u_box)
    velocity_barrier_into(vel, dq, vel_gain, M, torque_rate, l_box, u_box)
    r = torque_rows_into(M, nle, tau_max, torque_step, tau_prev, C, lo, hi, 0)
    if r < 0:
        return False
    m_dist = 0
    if caps.shape[0] > 0:
        m_dist = distance_rows_into(J, dJ, dq, joint_count, caps, obst, point, normal, v_obs,
                                    a_obs, dist, margin, k1, k2, C, lo, hi, r)  # fmt: skip
        if m_dist < 0:
            return False
    r += m_dist
    m_table = 0
    if table_ncols.shape[0] > 0:
        m_table = table_rows_into(J, dJ, dq, table_ncols, table_point, table_dist,
                                  table_influence, table_params, k1, k2, C, lo, hi, r)  # fmt: skip
        if m_table < 0:
            return False
    r += m_table
    if r < rows_used:
        free_rows(C, lo, hi, r, rows_used)
    settle_box(l_box, u_box)
    n = M.shape[0]
    tau_free = np.empty(n)
    for i in range(n):
        tau_free[i] = tau_imp[i] - nle[i]
    if weight == 0.0:
        for i in range(n):
            for k in range(n):
                H[i, k] = M[i, k]
            g[i] = -tau_free[i]
    else:
        qp_objective_into(M, task_metric, weight, tau_free, H, g)
    out[0], out[1], out[2] = m_dist, m_table, r
    return True


@njit(cache=True)
def any_above(z, start, stop, threshold):
    """Whether |z[i]| > threshold for some i in start..stop."""
    for i in range(start, stop):  # noqa: SIM110 (numba compiles loops, not generators)
        if abs(z[i]) > threshold:
            return True
    return False


@njit(cache=True)
def symmetric_from_upper(upper, out):
    """out = the symmetric matrix whose upper triangle (diagonal included) is `upper`'s
    (Pinocchio fills only the mass matrix's upper triangle)."""
    n = upper.shape[0]
    for i in range(n):
        for k in range(i, n):
            out[i, k] = upper[i, k]
            out[k, i] = upper[i, k]


@njit(cache=True)
def read_dynamics(M_upper, nle_src, J_src, dJ_src, frames, tcp, tcp_cols, M, nle, J, dJ, J_tcp,
                  p, R):  # fmt: skip
    """One step's reads of Pinocchio's results into the caller's arrays: M from its upper
    triangle, C dq + g, the world-frame joint Jacobians and their derivative, the TCP's
    placement (frames[tcp]: rotation column-major, then translation) and its Jacobian in the
    world-aligned TCP frame, J_tcp = [Jv + Jw x p; Jw] over the first tcp_cols joints (those
    that move it; the others' columns zero): pinocchio.getFrameJacobian's LOCAL_WORLD_ALIGNED."""
    symmetric_from_upper(M_upper, M)
    n = nle.shape[0]
    for k in range(n):
        nle[k] = nle_src[k]
        for i in range(6):
            J[i, k] = J_src[i, k]
            dJ[i, k] = dJ_src[i, k]
    f = frames[tcp]
    for i in range(3):
        p[i] = f[9 + i]
        for j in range(3):
            R[i, j] = f[3 * j + i]
    px, py, pz = p[0], p[1], p[2]
    for k in range(n):
        if k < tcp_cols:
            wx, wy, wz = J[3, k], J[4, k], J[5, k]
            J_tcp[0, k] = J[0, k] + (wy * pz - wz * py)
            J_tcp[1, k] = J[1, k] + (wz * px - wx * pz)
            J_tcp[2, k] = J[2, k] + (wx * py - wy * px)
            J_tcp[3, k], J_tcp[4, k], J_tcp[5, k] = wx, wy, wz
        else:
            for i in range(6):
                J_tcp[i, k] = 0.0


@njit(cache=True)
def all_finite(a):
    """np.isfinite(a).all() for an array of any shape: 0.4 us against numpy's 2.4 (7 numbers)."""
    for v in a.flat:  # noqa: SIM110 (a loop, not all() of a generator: numba compiles loops)
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True)
def valid_obstacles(position, velocity, acceleration, radius):
    """Whether every obstacle's position, velocity and acceleration (K, 3) are finite and its
    radius (K,) a positive finite number: 1 us against 30 for the five numpy checks."""
    for k in range(radius.shape[0]):
        if not (np.isfinite(radius[k]) and radius[k] > 0.0):
            return False
        for j in range(3):
            if not (
                np.isfinite(position[k, j])
                and np.isfinite(velocity[k, j])
                and np.isfinite(acceleration[k, j])
            ):
                return False
    return True


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel now, not in the first control step."""
    z6, z7 = np.zeros(6), np.zeros(7)
    J, M = np.eye(6, 7), np.eye(7)
    impedance_torque(J, M, z7, z7, z7, z6, z6, z6, z6, 1.0, 1.0, 1.0, z7, 1e-4)
    z3, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    impedance_step(J, M, z7, z7, z7, z3, np.eye(3), z3, quat, z3, z3, z3, z3, z6, 1.0, 1.0, 1.0,
                   z7, 1e-4, z6.copy(), M.copy())  # fmt: skip
    rotation_log(np.eye(3), z3.copy())
    pts = np.zeros((1, 3))
    idx = np.zeros(1, dtype=np.int64)
    distance_rows(J, J, z7, idx, pts, pts, pts, pts, np.zeros(1), 0.0, 1.0, 1.0)
    torque_window(z7 + 1.0, 1.0, z7)
    limit_barrier_into(z7, z7, z7, z7, 1.0, 1.0, z7.copy(), z7.copy())
    velocity_barrier_into(z7, z7, 1.0, M, 1.0, z7.copy(), z7.copy())
    a, b = np.zeros((2, 3)), np.ones((2, 3))
    broad_phase(a, b, np.ones(2), pts, np.ones(1), 0.1, 4, 2)
    pair_geometry(a, b, np.ones(2), pts, np.ones(1), idx, idx)
    near_pairs(a, b, np.ones(2), pts, np.ones(1), 0.1, 4, 2)
    # as controller.dynamics.frame_placements gives them: a strided, read-only view
    frames = np.lib.stride_tricks.as_strided(np.zeros(24), shape=(2, 12), strides=(96, 8),
                                             writeable=False)  # fmt: skip
    capsule_ends(frames, idx, pts, pts, np.zeros((1, 3, 3)))
    table_distances(a, b, idx, np.ones(1), 0.0, pts, np.zeros(1))
    C, lo, hi = np.zeros((9, 7)), np.zeros(9), np.zeros(9)
    distance_rows_into(J, J, z7, idx, idx, idx, pts, pts, pts, pts, np.zeros(1), 0.0, 1.0, 1.0,
                       C, lo, hi, 0)  # fmt: skip
    params = np.array([0.0, 1.0, 0.1, 1.0])
    table_rows_into(J, J, z7, idx, pts, np.zeros(1), 0.1, params, 1.0, 1.0, C, lo, hi, 0)
    braking_speed(0.1, 0.0, 0.1)
    torque_rows_into(M, z7, z7 + 1.0, 1.0, z7, C, lo, hi, 0)
    free_rows(C, lo, hi, 0, 1)
    settle_box(z7.copy(), z7.copy())
    qp_objective_into(M, M, 1.0, z7, M.copy(), z7.copy())
    any_above(z7, 0, 7, 1.0)
    rows = np.zeros(3, dtype=np.int64)
    for weight in (0.0, 1.0):
        fill_problem(M, z7, z7, z7, J, J, z7, z7, M, weight, z7 + 1.0, 1.0, z7 - 1.0, z7 + 1.0,
                     1.0, 1.0, z7 + 1.0, 1.0, 1.0, idx, idx, idx, pts, pts, np.zeros(1), pts,
                     pts, 0.0, 1.0, 1.0, idx, pts, np.zeros(1), 0.1, params, M.copy(), z7.copy(),
                     C, lo, hi, z7.copy(), z7.copy(), 9, rows)  # fmt: skip
    symmetric_from_upper(np.asfortranarray(M), M.copy())  # Pinocchio's data.M is column-major
    J6 = np.asfortranarray(np.eye(6, 7))
    read_dynamics(np.asfortranarray(M), z7, J6, J6, frames, 1, 7, M.copy(), z7.copy(), J.copy(),
                  J.copy(), J.copy(), z3.copy(), np.eye(3))  # fmt: skip
    all_finite(z7)
    all_finite(pts)
    valid_obstacles(pts, pts, pts, np.ones(1))
