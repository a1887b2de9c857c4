"""Spherical obstacles as an ambient metric on positions (paper Sec. IV-B, docs/design.md 3):

    M_X(x) = a(x) I,   a(x) = 1 + sum_i eta_i exp(-|x - o_i|^2 / (2 w_i^2)),   w_i = W r_i,

W = model.obstacle_width.AMBIENT_WIDTH: the sphere's surface is 3 bump widths out.

A soft constraint: eta scales how much longer a path through the obstacle becomes. The spheres
are geometry.spheres.Spheres (their centres and radii; velocities play no part here), each with
its eta beside them. numpy twin of
model.metric.ambient_factor (ambient_factor), and the same factor for compiled kernels
(factor_between: the planner's run time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from geometry.spheres import Spheres
from model.obstacle_width import AMBIENT_WIDTH

# beyond this distance an obstacle changes an edge weight's ambient factor by less than this
INFLUENCE_TOLERANCE = 1e-9


def etas(spheres: Spheres, eta: float | np.ndarray) -> np.ndarray:
    """(K,) the cost scale of each sphere (one eta for all, or one each)."""
    return np.broadcast_to(np.asarray(eta, dtype=float), (len(spheres),)).copy()


def check_spheres(spheres: Spheres, eta: np.ndarray, position_dim: int) -> None:
    """ValueError (one line) for spheres the metric cannot take: centres of the wrong size or
    not finite, radii not positive, eta negative or not finite."""
    if len(spheres) and spheres.position.shape[1] != position_dim:
        raise ValueError(f"obstacle centre has {spheres.position.shape[1]} values, the model's "
                         f"positions {position_dim}")  # fmt: skip
    for c, r, e in zip(spheres.position.tolist(), spheres.radius.tolist(), eta.tolist(),
                       strict=True):  # fmt: skip
        if not all(math.isfinite(x) for x in c):
            raise ValueError(f"obstacle centre must be finite (got {tuple(c)})")
        if not (r > 0 and math.isfinite(r)):
            raise ValueError(f"obstacle radius must be positive (got {r})")
        if not (e >= 0 and math.isfinite(e)):
            raise ValueError(f"obstacle eta must be non-negative (got {e})")


def influence_radius(spheres: Spheres, eta: np.ndarray,
                     tolerance: float = INFLUENCE_TOLERANCE) -> list[float]:  # fmt: skip
    """Each sphere's distance beyond which eta exp(-d^2 / 2w^2) < tolerance."""
    return [0.0 if e <= tolerance else AMBIENT_WIDTH * r * math.sqrt(2.0 * math.log(e / tolerance))
            for r, e in zip(spheres.radius.tolist(), eta.tolist(), strict=True)]  # fmt: skip


def sphere_arrays(
    spheres: Spheres, eta: np.ndarray, dim: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres (K, dim), scale -1 / (2 w^2) (K,), eta (K,)) of the spheres, for the kernels."""
    centres = np.array(spheres.position, dtype=float).reshape(-1, dim)
    scale = np.array([-0.5 / (AMBIENT_WIDTH * r) ** 2 for r in spheres.radius.tolist()],
                     dtype=float)  # fmt: skip
    return centres, scale, np.array(eta, dtype=float)


@njit(cache=True)
def factor_between(x, y, i, centres, scale, eta):
    """ambient_factor at the midpoint of rows i of positions x and y (B, P), for the spheres as
    sphere_arrays gives them."""
    a = 1.0
    for k in range(len(eta)):
        d2 = 0.0
        for j in range(x.shape[1]):
            d = 0.5 * (x[i, j] + y[i, j]) - centres[k, j]
            d2 += d * d
        a += eta[k] * np.exp(d2 * scale[k])
    return a


def ambient_factor(x: np.ndarray, spheres: Spheres, eta: np.ndarray) -> np.ndarray:
    """a(x) for positions x (B, P)."""
    a = np.ones(len(x))
    for c, r, e in zip(spheres.position, spheres.radius.tolist(), eta.tolist(), strict=True):
        d2 = ((x - c) ** 2).sum(-1)
        a += e * np.exp(-0.5 * d2 / (AMBIENT_WIDTH * r) ** 2)
    return a
