"""planner.pchip: the compiled PCHIP is scipy's PchipInterpolator."""

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from planner.pchip import pchip


@pytest.mark.parametrize("seed", range(20))
def test_pchip_equals_scipy(seed: int) -> None:
    """Random knots and values, with flat runs and turning points, sampled past both ends."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    t = np.cumsum(rng.uniform(1e-3, 1.0, n))
    y = rng.normal(size=(n, 3))
    if n > 3:
        y[n // 2] = y[n // 2 - 1]  # a flat piece: zero slopes next to it
    u = np.r_[np.linspace(t[0] - 0.2, t[-1] + 0.2, 301), t]  # the knots themselves too
    expected = PchipInterpolator(t, y)(u)
    np.testing.assert_allclose(pchip(t, y, u), expected, rtol=1e-12, atol=1e-12)


def test_pchip_is_monotone_between_points() -> None:
    """Between two points the curve stays in their box (no overshoot out of a zig-zag)."""
    t = np.arange(8.0)
    y = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2], [3, 2], [3, 3], [4, 3.0]])
    u = np.linspace(0, 7, 701)
    out = pchip(t, y, u)
    i = np.minimum(np.floor(u).astype(int), 6)
    lo, hi = np.minimum(y[i], y[i + 1]), np.maximum(y[i], y[i + 1])
    assert np.all(out >= lo - 1e-12) and np.all(out <= hi + 1e-12)
