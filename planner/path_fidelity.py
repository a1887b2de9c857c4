"""How closely a planned path reproduces a demonstration (paper Sec. IV-A): mean distances after
dynamic time warping, total rotation. Used by the fidelity tests and by the held-out model
selection (app.seed_selection)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _dtw_path_cost(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Matched index pairs (i, j) of the cheapest monotone alignment of a cost matrix (N, M)."""
    n, m = cost.shape
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            acc[i, j] = cost[i - 1, j - 1] + min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
    ii, jj = [n - 1], [m - 1]
    i, j = n, m
    while i > 1 or j > 1:
        a, b, c = acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]
        if a <= b and a <= c:
            i, j = i - 1, j - 1
        elif b <= c:
            i -= 1
        else:
            j -= 1
        ii.append(i - 1)
        jj.append(j - 1)
    return np.array(ii[::-1]), np.array(jj[::-1])


def orientation_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between orientations (rows), either sign: the rotation angle of unit quaternions
    (Q = 4), the angle between the axes of other unit vectors (the toy's S^2), as
    model.training.orientation_error_deg measures it."""
    c = np.clip(np.abs(np.sum(a * b, axis=-1)), 0.0, 1.0)
    return np.degrees((2.0 if a.shape[-1] == 4 else 1.0) * np.arccos(c))


def dtw_distances(
    pos_a: np.ndarray, quat_a: np.ndarray, pos_b: np.ndarray, quat_b: np.ndarray
) -> tuple[float, float]:
    """(mean position distance, in the positions' units; mean orientation distance, degrees)
    along the DTW alignment of path a and path b, aligned on position."""
    cost = np.linalg.norm(pos_a[:, None] - pos_b[None], axis=2)
    i, j = _dtw_path_cost(cost)
    return float(cost[i, j].mean()), float(orientation_angle_deg(quat_a[i], quat_b[j]).mean())


def total_rotation_deg(quat: np.ndarray) -> float:
    """Rotation from the first orientation to the last."""
    return float(orientation_angle_deg(quat[0], quat[-1]))
