"""The spline-energy geodesic (paper eq. 13) keeps its end points and shortens the curve it
starts from; with an obstacle it moves off it (a soft constraint: on the narrow toy manifold by
a few millimetres' worth)."""

from __future__ import annotations

import numpy as np

from model.checkpoint import load_checkpoint
from planner.curve_length import segment_lengths
from planner.numpy_vae import NumpyVAE
from planner.spline_energy import spline_energy_geodesic
from tests.planner.conftest import PRETRAINED
from tests.planner.metric_spheres import metric


def test_spline_energy_shortens_a_detour_and_keeps_the_ends():
    vae = NumpyVAE(load_checkpoint(PRETRAINED / "toy_jc.pt")[0])
    a = vae.centres[0]  # and a centre about 6 bandwidths away: a short stretch on the data
    b = vae.centres[np.argmin(abs(np.linalg.norm(vae.centres - a, axis=1) - 6 * vae.bandwidth))]
    mid = 0.5 * (a + b) + 0.5 * vae.bandwidth * np.array([1.0, -1.0])  # a bent initial curve
    initial = np.concatenate([np.linspace(a, mid, 20), np.linspace(mid, b, 20)[1:]])
    L0 = segment_lengths(vae.decode(initial)).sum()
    z, L = spline_energy_geodesic(vae, initial, max_iter=100)
    assert np.allclose(z[0], a) and np.allclose(z[-1], b)
    assert L <= L0 * 1.001
    assert np.isclose(L, segment_lengths(vae.decode(z)).sum())
    centre = tuple(vae.decode(z[len(z) // 2][None]).mu[0])
    sphere = metric((centre, 0.05, 50.0))
    z_o, L_o = spline_energy_geodesic(vae, z, *sphere, max_iter=100)
    dist = lambda c: np.linalg.norm(vae.decode(c).mu - np.asarray(centre), axis=1).min()  # noqa: E731
    assert L_o < segment_lengths(vae.decode(z), *sphere).sum()  # shorter under the obstacle metric
    assert dist(z) < 1e-6 and dist(z_o) > 1e-3  # pushed off the obstacle centre
