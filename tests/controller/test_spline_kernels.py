"""The compiled spline arithmetic of PosePath against scipy's own spline evaluation and the
kinematics written out in numpy (docs/design.md section 5: omega_s = 2 vec(Q' conj Q) / |Q|^2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from controller.quaternion import quat_from_rotvec, quat_multiply
from controller.spline_kernels import (
    continuous_signs,
    cubic_spline_coefficients,
    first_nonfinite_row,
    lookahead_min,
    speed_caps,
    spline_arc_length,
    spline_grid,
    strictly_increasing,
    turn_rows,
    unit_rows,
    window_min,
)

SIZES = [2, 3, 4, 5, 10, 100, 400]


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


def random_data(rng: np.random.Generator, n: int):
    """Increasing x (n,) with steps spread over a factor of 100, y (n, 7) and a start slope (7,)."""
    h = rng.uniform(1e-3, 1.0) * np.exp(rng.uniform(0.0, math.log(100.0), n - 1))
    x = rng.normal() + np.r_[0.0, np.cumsum(h)]
    return x, rng.uniform(0.1, 10.0) * rng.normal(size=(n, 7)), rng.normal(size=7)


def scipy_bc(clamped: bool, d: np.ndarray):
    return ((1, d), "not-a-knot") if clamped else "not-a-knot"


def in_y_units(c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Coefficient c[p, i] times h_i^(3 - p): its share of the value over interval i."""
    return c * h[None, :, None] ** np.arange(3, -1, -1)[:, None, None]


@pytest.mark.parametrize("clamped", [False, True])
@pytest.mark.parametrize("n", SIZES)
def test_coefficients_match_scipy(n, clamped):
    rng = np.random.default_rng(n + 1000 * clamped)
    for _ in range(5):
        x, y, d = random_data(rng, n)
        want = CubicSpline(x, y, axis=0, bc_type=scipy_bc(clamped, d)).c
        got = cubic_spline_coefficients(x, y, d, clamped)
        assert got.shape == want.shape == (4, n - 1, 7)
        h = np.diff(x)
        np.testing.assert_allclose(in_y_units(got, h), in_y_units(want, h), rtol=1e-10,
                                   atol=1e-11 * np.abs(y).max())  # fmt: skip


def test_start_slope_is_ignored_unless_clamped():
    x, y, d = random_data(np.random.default_rng(1), 10)
    a = cubic_spline_coefficients(x, y, d, False)
    np.testing.assert_array_equal(a, cubic_spline_coefficients(x, y, np.zeros(7), False))


@pytest.mark.parametrize("clamped", [False, True])
@pytest.mark.parametrize("n", SIZES)
def test_spline_interpolates_and_meets_its_conditions(n, clamped):
    """Without scipy: through the data, C2 at the inner knots, slope d at x[0] when clamped,
    and not-a-knot (no jump in the third derivative) at x[1] / x[-2]."""
    x, y, d = random_data(np.random.default_rng(n + 7), n)
    c = cubic_spline_coefficients(x, y, d, clamped)
    h = np.diff(x)
    atol = 1e-12 * np.abs(y).max()
    # value and first two derivatives, times h^k, at the start and at the end of each interval
    t = in_y_units(c, h)
    start = np.stack([t[3], t[2], 2.0 * t[1]])
    end = np.stack(
        [t[0] + t[1] + t[2] + t[3], 3.0 * t[0] + 2.0 * t[1] + t[2], 6.0 * t[0] + 2.0 * t[1]]
    )
    np.testing.assert_array_equal(start[0], y[:-1])
    np.testing.assert_allclose(end[0], y[1:], rtol=1e-10, atol=atol)
    # C2 at the inner knots: derivative k times h^k of the shorter of the two intervals
    k = np.arange(3)[:, None, None]
    hmin = np.minimum(h[:-1], h[1:])[None, :, None]
    left, right = end[:, :-1] * (hmin / h[:-1, None]) ** k, start[:, 1:] * (hmin / h[1:, None]) ** k
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=atol)
    if clamped:  # not bit for bit: the elimination may swap the first two rows (so may scipy's)
        np.testing.assert_allclose(c[2, 0], d, rtol=1e-12, atol=1e-14)
    # not-a-knot: the third derivative's jump at x[-2] (and x[1]), on the shorter interval's scale
    if n >= 3:
        hm = min(h[-1], h[-2]) ** 3
        np.testing.assert_allclose(c[0, -1] * hm, c[0, -2] * hm, rtol=1e-9, atol=atol)
    if n >= 3 and not clamped:
        hm = min(h[0], h[1]) ** 3
        np.testing.assert_allclose(c[0, 0] * hm, c[0, 1] * hm, rtol=1e-9, atol=atol)
    if n == 2 and not clamped:  # scipy's convention: the chord
        np.testing.assert_allclose(t[:2, 0], 0.0, atol=atol)


def test_window_min_is_the_minimum_over_each_window() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 2, 3, 17, 600):
        a = rng.random(n)
        end = np.minimum(np.arange(n) + rng.integers(0, 40, n), n - 1)
        want = np.array([a[i : k + 1].min() for i, k in enumerate(end)])
        assert np.array_equal(window_min(a, end), want)
    a[[5, 300]] = np.nan  # NaN wins, as in np.minimum
    want = np.array([a[i : k + 1].min() for i, k in enumerate(end)])
    assert np.array_equal(window_min(a, end), want, equal_nan=True)


def test_turn_rows_is_the_numpy_rotation_to_the_last_bit():
    """exp(w_i r) * q_i as quat_from_rotvec and quat_multiply give it, rows with w_i = 0 kept."""
    rng = np.random.default_rng(3)
    for trial in range(300):
        n = 1 + trial % 250
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        r = rng.normal(size=3) * 10.0 ** rng.uniform(-10, 0.5)
        w = np.clip(rng.uniform(-0.5, 1.5, n), 0.0, 1.0)
        expected = quat_multiply(quat_from_rotvec(w[:, None] * r[None]), q)
        got = turn_rows(q, r, w)
        assert np.array_equal(got[w > 0], expected[w > 0]), trial
        assert np.array_equal(got[w == 0], q[w == 0]), trial


def test_continuous_signs_is_the_numpy_sign_walk_to_the_last_bit():
    """The rows flipped where the running parity of negative consecutive dots is odd (the numpy
    formula quat_make_continuous had), signed zeros included."""
    rng = np.random.default_rng(4)
    for trial in range(300):
        q = rng.normal(size=(2 + trial % 200, 4))
        if trial % 3 == 0:
            q[:, 0] = -0.0
        flips = np.sum(q[1:] * q[:-1], axis=1) < 0.0
        sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
        expected = q * sign[:, None]
        got = continuous_signs(q)
        assert np.array_equal(got, expected)
        assert np.array_equal(np.signbit(got), np.signbit(expected))


def test_speed_caps_and_lookahead_are_the_numpy_formulas_to_the_last_bit():
    """The grid's speed cap (zeros in the derivatives giving inf, NaN winning) and its minimum
    over the look-ahead window, against the numpy expressions PosePath._build_grid had."""
    rng = np.random.default_rng(5)
    for trial in range(300):
        n = 2 + trial % 300
        sp, sw, cp, cw = (np.abs(rng.normal(size=n)) * 10.0 ** rng.uniform(-3, 2) for _ in range(4))
        for a in (sp, sw, cp, cw):
            a[rng.random(n) < 0.05] = 0.0
        if trial % 10 == 0:
            cw[rng.integers(n)] = np.nan
        v_lin, v_ang, an_lin, an_ang = rng.uniform(0.05, 2.0, 4)
        with np.errstate(divide="ignore", invalid="ignore"):
            cap = np.minimum.reduce([np.full_like(sp, v_lin), v_lin / sp, v_ang / sw,
                                     np.sqrt(an_lin / cp), np.sqrt(an_ang / cw)])  # fmt: skip
        expected = np.maximum(cap, 1e-4)
        got = speed_caps(sp, sw, cp, cw, v_lin, v_ang, an_lin, an_ang)
        assert np.array_equal(got, expected, equal_nan=True), trial
        g = np.cumsum(rng.uniform(0.0, 0.01, n)) * (rng.random(n) > 0.05)  # repeats too
        g = np.maximum.accumulate(g)
        ahead = rng.uniform(0.0, 0.05)
        end = np.searchsorted(g, np.concatenate([g[1:], g[-1:]]) + ahead, side="left")
        expected = window_min(got, np.minimum(end, n - 1))
        assert np.array_equal(lookahead_min(g, got, ahead), expected, equal_nan=True), trial


def test_path_input_checks_are_the_numpy_checks():
    """The validation kernels of PosePath's inputs against the numpy expressions they replace:
    the first non-finite row, the unit rows (to the last bit) and the first norm off 1, and
    strictly increasing knots."""
    rng = np.random.default_rng(6)
    for trial in range(500):
        n = 1 + trial % 200
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        q *= 1.0 + rng.normal(size=(n, 1)) * 10.0 ** rng.uniform(-6, -2)
        if trial % 4 == 0:
            q[rng.integers(n), rng.integers(4)] = np.nan
        e = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
        assert first_nonfinite_row(q) == (e[0] if e.size else -1)
        if e.size:
            continue
        norm = np.linalg.norm(q, axis=1)
        off = np.flatnonzero(np.abs(norm - 1.0) > 1e-3)
        unit, bad, bad_norm = unit_rows(q, 1e-3)
        assert np.array_equal(unit, q / norm[:, None])
        assert bad == (off[0] if off.size else -1)
        assert bad < 0 or bad_norm == norm[bad]
        s = np.cumsum(rng.uniform(0.0, 1.0, n + 1))
        if trial % 3 == 0:
            s[rng.integers(n + 1)] = s[0]
        assert strictly_increasing(s) == bool(np.all(s[1:] > s[:-1]))
