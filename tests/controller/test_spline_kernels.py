"""The compiled spline arithmetic of PosePath against scipy's own spline evaluation and the
kinematics written out in numpy (DESIGN.md section 5: omega_s = 2 vec(Q' conj Q) / |Q|^2)."""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from controller.quaternion import quat_from_rotvec, quat_multiply
from controller.spline_kernels import spline_arc_length, spline_grid


def vec_ab_conj(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """vec(A * conj(B)) for quaternion rows (w first)."""
    return B[:, :1] * A[:, 1:] - A[:, :1] * B[:, 1:] - np.cross(A[:, 1:], B[:, 1:])


def kinematics(cs: CubicSpline, s: np.ndarray):
    """(p, unit q, |p'|, |omega_s|, |p''|, |omega_s'|) at s, from scipy's evaluation."""
    X, D1, D2 = cs(s), cs(s, 1), cs(s, 2)
    Q, Q1, Q2 = X[:, 3:], D1[:, 3:], D2[:, 3:]
    n2 = np.sum(Q * Q, axis=1, keepdims=True)
    w = 2.0 * vec_ab_conj(Q1, Q) / n2
    dw = 2.0 * vec_ab_conj(Q2, Q) / n2 - 2.0 * np.sum(Q * Q1, axis=1, keepdims=True) / n2 * w
    norm = np.linalg.norm
    return (X[:, :3], Q / np.sqrt(n2), norm(D1[:, :3], axis=1), norm(w, axis=1),
            norm(D2[:, :3], axis=1), norm(dw, axis=1))  # fmt: skip


def example_spline(n: int = 40) -> CubicSpline:
    """An arc that turns the hand as it goes, on a chord-length-like, uneven parameter."""
    rng = np.random.default_rng(0)
    th = np.linspace(0.0, math.pi, n)
    p = np.stack([0.5 + 0.15 * np.cos(th), 0.15 * np.sin(th), 0.3 + 0.05 * th], axis=1)
    q = np.array([quat_multiply(quat_from_rotvec([0.0, 0.3 * t, 0.8 * t]), [0.0, 1.0, 0.0, 0.0])
                  for t in th])  # fmt: skip
    s = np.r_[0.0, np.cumsum(rng.uniform(0.01, 0.03, n - 1))]
    return CubicSpline(s, np.hstack([p, q]), axis=0, bc_type="not-a-knot")


def test_grid_matches_scipy_and_numpy():
    cs = example_spline()
    g, *got = spline_grid(cs.x, cs.c, 4)
    x = cs.x
    frac = np.arange(4) / 4
    want_g = np.r_[(x[:-1, None] + frac[None] * np.diff(x)[:, None]).ravel(), x[-1]]
    np.testing.assert_allclose(g, want_g, rtol=0, atol=1e-15)
    for a, b in zip(got, kinematics(cs, g), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)


def test_arc_length_is_the_quadrature_of_the_scaled_speed():
    cs = example_spline()
    rho = 0.5
    gx, gw = np.polynomial.legendre.leggauss(5)
    s = spline_arc_length(cs.x, cs.c, gx, gw, rho)
    # the same quadrature with scipy's evaluation
    h = np.diff(cs.x)
    u = (cs.x[:-1, None] + 0.5 * h[:, None] * (gx[None] + 1.0)).ravel()
    _, _, sp, sw, _, _ = kinematics(cs, u)
    speed = np.sqrt(sp**2 + rho**2 * sw**2).reshape(-1, len(gx))
    np.testing.assert_allclose(s, np.r_[0.0, np.cumsum(0.5 * h * (speed @ gw))], atol=1e-12)
    # and it is the integral: against a fine trapezoid rule (5 Gauss points leave ~1e-6 over
    # the 0.9 of scaled length; the spline's speed is not a polynomial)
    fine = np.linspace(cs.x[0], cs.x[-1], 200_001)
    _, _, sp, sw, _, _ = kinematics(cs, fine)
    speed = np.sqrt(sp**2 + rho**2 * sw**2)
    trap = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))]
    np.testing.assert_allclose(s, np.interp(cs.x, fine, trap), rtol=0, atol=2e-6)
    assert s[0] == 0.0 and np.all(np.diff(s) > 0)
