"""Unit quaternion helpers, (w, x, y, z) order everywhere (docs/design.md section 2).

All functions take arrays whose last axis holds the 4 (or 3, or 3x3) components and broadcast
over leading axes. Rotations map body to world: v_world = R(q) v_body, and the world-frame angular
velocity of a moving q(t) is omega = 2 vec(q_dot * conj(q)).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from controller.spline_kernels import continuous_signs

Array = NDArray[np.float64]

ZERO_NORM = 1e-12  # a norm at or under this is no rotation (quat_normalize, quat_angle)


def xyzw_to_wxyz(q: ArrayLike) -> Array:
    """Reorder (x, y, z, w) (Pinocchio's `coeffs()`, scipy's default) to (w, x, y, z)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., 0:3]], axis=-1)


def wxyz_to_xyzw(q: ArrayLike) -> Array:
    """Reorder (w, x, y, z) to (x, y, z, w) for Pinocchio's `Quaternion(coeffs)`."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def quat_normalize(q: ArrayLike) -> Array:
    """Scale to unit norm; raises ValueError on a (near) zero quaternion."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n < ZERO_NORM) or not np.all(np.isfinite(n)):
        raise ValueError("cannot normalise a zero or non-finite quaternion")
    return q / n


def quat_conjugate(q: ArrayLike) -> Array:
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_multiply(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product a * b (apply b first, then a)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_to_matrix(q: ArrayLike) -> Array:
    """Rotation matrix (..., 3, 3) of (not necessarily unit) quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(quat_normalize(q), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def matrix_to_quat(R: ArrayLike) -> Array:
    """Unit quaternion (..., 4) with w >= 0 of rotation matrices (..., 3, 3)."""
    R = np.asarray(R, dtype=float)
    flat = R.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat(canonical=True, scalar_first=True)
    return q.reshape((*R.shape[:-2], 4))


def quat_to_rotvec(q: ArrayLike) -> Array:
    """Rotation vector (angle * axis, angle in [0, pi]) of quaternions; sign-invariant."""
    q = np.asarray(q, dtype=float)
    w = q[..., :1]
    v = q[..., 1:]
    sign = np.where(w < 0.0, -1.0, 1.0)
    w = w * sign
    v = v * sign
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, w)
    # angle / sin(angle / 2) -> 2 as the angle -> 0
    scale = np.where(s > 1e-9, angle / np.maximum(s, 1e-300), 2.0 / np.maximum(w, 1e-300))
    return v * scale


def quat_from_rotvec(r: ArrayLike) -> Array:
    """Unit quaternion of rotation vectors (..., 3)."""
    r = np.asarray(r, dtype=float)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half) / angle, with its series near zero
    k = np.where(angle > 1e-8, np.sin(half) / np.maximum(angle, 1e-300), 0.5 - angle**2 / 48.0)
    return np.concatenate([np.cos(half), r * k], axis=-1)


def quat_angle(q0: ArrayLike, q1: ArrayLike) -> Array | float:
    """Angle in [0, pi] of the rotation between two orientations; invariant to both signs."""
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    d = quat_multiply(quat_conjugate(q0), q1)
    n = np.linalg.norm(q0, axis=-1) * np.linalg.norm(q1, axis=-1)
    ang = 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))
    ang = np.where(n > ZERO_NORM, ang, np.nan)
    return float(ang) if ang.ndim == 0 else ang


def quat_slerp(q0: ArrayLike, q1: ArrayLike, t: ArrayLike) -> Array:
    """Spherical interpolation along the shortest arc; t (scalar or (T,)) in [0, 1].

    Returns (4,) for scalar t with (4,) inputs, else broadcasts t over a new leading axis:
    q0, q1 (..., 4) with t (T,) gives (T, ..., 4). The result starts at q0 with q0's sign.
    """
    q0 = quat_normalize(q0)
    q1 = quat_normalize(q1)
    t_arr = np.asarray(t, dtype=float)
    d = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(d < 0.0, -q1, q1)
    d = np.abs(d)
    omega = np.arccos(np.clip(d, -1.0, 1.0))
    sin_o = np.sin(omega)
    tt = t_arr.reshape(t_arr.shape + (1,) * q0.ndim)
    near = sin_o < 1e-9
    safe = np.where(near, 1.0, sin_o)
    w0 = np.where(near, 1.0 - tt, np.sin((1.0 - tt) * omega) / safe)
    w1 = np.where(near, tt, np.sin(tt * omega) / safe)
    return quat_normalize(w0 * q0 + w1 * q1)


def quat_make_continuous(q: ArrayLike) -> Array:
    """Flip signs along a sequence (N, 4) so consecutive quaternions have a non-negative dot."""
    q = np.array(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"expected an (N, 4) array of quaternions, got shape {q.shape}")
    if len(q) < 2:
        return q
    return continuous_signs(np.ascontiguousarray(q))  # compiled: 99 us in numpy (200 rows)


def quat_error_rotvec(q_target: ArrayLike, q: ArrayLike) -> Array:
    """World-frame rotation vector r with exp(r) * q = q_target (log(R_d R^T), docs/design.md 5)."""
    return quat_to_rotvec(quat_multiply(q_target, quat_conjugate(q)))
