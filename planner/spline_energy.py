"""The spline-energy geodesic (paper eq. 13): the slower, offline reference for the graph.

A cubic spline through the fixed end points and K free control points (uniform parameter) is
sampled at T points; its discrete energy

    E = (T - 1) sum_i |f(c(t_{i+1})) - f(c(t_i))|^2,   f = (mu, sigma, m, s) with the ambient
                                                        factor on the position part,

is minimised over the control points (scipy L-BFGS-B), starting from a given latent curve (the
graph geodesic). Energy, not length, is minimised, so the result is traversed at constant speed.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize

from geometry.spheres import Spheres
from planner.curve_length import segment_lengths
from planner.numpy_vae import NumpyVAE


def spline_energy_geodesic(
    vae: NumpyVAE,
    initial: np.ndarray,
    spheres: Spheres | None = None,
    eta: float | np.ndarray = 0.0,
    n_control: int = 8,
    samples: int = 100,
    max_iter: int = 200,
) -> tuple[np.ndarray, float]:
    """(latent curve (samples, d), Riemannian length) of the optimised spline between
    initial[0] and initial[-1]; `initial` (N, d) is resampled to place the control points."""
    initial = np.asarray(initial, dtype=float)
    seg = np.linalg.norm(np.diff(initial, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)] / max(seg.sum(), 1e-12)
    knots = np.linspace(0.0, 1.0, n_control + 2)
    ctrl0 = np.stack([np.interp(knots, s, initial[:, k]) for k in range(initial.shape[1])], 1)
    ends = ctrl0[[0, -1]]
    t = np.linspace(0.0, 1.0, samples)
    d = initial.shape[1]

    def curve(free: np.ndarray) -> np.ndarray:
        ctrl = np.concatenate([ends[:1], free.reshape(n_control, d), ends[1:]])
        return CubicSpline(knots, ctrl, bc_type="natural")(t)

    def energy(free: np.ndarray) -> float:
        lengths = segment_lengths(vae.decode(curve(free)), spheres, eta)
        return float((samples - 1) * np.sum(lengths**2))

    res = minimize(energy, ctrl0[1:-1].ravel(), method="L-BFGS-B",
                   options={"maxiter": max_iter})  # fmt: skip
    z = curve(res.x)
    return z, float(segment_lengths(vae.decode(z), spheres, eta).sum())
