"""Spherical obstacles as an ambient metric on positions (paper Sec. IV-B, docs/design.md 3):

    M_X(x) = a(x) I,   a(x) = 1 + sum_i eta_i exp(-|x - o_i|^2 / (2 r_i^2)).

A soft constraint: eta scales how much longer a path through the obstacle becomes. numpy twin of
model.metric.ambient_factor (ambient_factor), and the same factor for compiled kernels
(factor_between: the planner's run time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

# beyond this distance an obstacle changes an edge weight's ambient factor by less than this
INFLUENCE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Sphere:
    """An obstacle of the ambient metric: centre (P,) in metres, radius r (m), cost scale eta."""

    centre: tuple[float, ...]
    radius: float
    eta: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(c) for c in self.centre):
            raise ValueError(f"obstacle centre must be finite (got {self.centre})")
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise ValueError(f"obstacle radius must be positive (got {self.radius})")
        if not (self.eta >= 0 and math.isfinite(self.eta)):
            raise ValueError(f"obstacle eta must be non-negative (got {self.eta})")

    def influence_radius(self, tolerance: float = INFLUENCE_TOLERANCE) -> float:
        """Distance beyond which eta exp(-d^2 / 2r^2) < tolerance."""
        if self.eta <= tolerance:
            return 0.0
        return self.radius * math.sqrt(2.0 * math.log(self.eta / tolerance))


def sphere_arrays(
    spheres: list[Sphere] | tuple[Sphere, ...], dim: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres (K, dim), scale -1 / (2 r^2) (K,), eta (K,)) of the spheres, for the kernels."""
    centres = np.array([sp.centre for sp in spheres], dtype=float).reshape(-1, dim)
    scale = np.array([-0.5 / sp.radius**2 for sp in spheres], dtype=float)
    eta = np.array([sp.eta for sp in spheres], dtype=float)
    return centres, scale, eta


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


def ambient_factor(x: np.ndarray, spheres: list[Sphere] | tuple[Sphere, ...]) -> np.ndarray:
    """a(x) for positions x (B, P)."""
    a = np.ones(len(x))
    for sp in spheres:
        d2 = ((x - np.asarray(sp.centre)) ** 2).sum(-1)
        a += sp.eta * np.exp(-0.5 * d2 / sp.radius**2)
    return a
