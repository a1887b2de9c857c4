"""Riemannian length of a sampled latent curve, the discrete form of the curve length under the
induced metric (paper Sec. IV): the sum over consecutive samples of the embedding distance

    sqrt(a(mu_mid) (|d mu|^2 + |d sigma|^2) + |d m|^2 + |d s|^2),

the same split as the graph's edge weights (planner.latent_graph), a the obstacles' ambient
factor at the segment's mean decoded position. Compiled (numba): the planner takes these lengths
for a few thousand segments a query.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from geometry.spheres import Spheres
from planner.ambient import etas, factor_between, sphere_arrays
from planner.numpy_vae import Decoded


def segment_lengths(d: Decoded, spheres: Spheres | None = None,
                    eta: float | np.ndarray = 0.0) -> np.ndarray:  # fmt: skip
    """(B-1,) embedding lengths of the segments between B consecutive decoded samples, with the
    metric of `spheres` (each with its cost scale `eta`; None: no obstacles)."""
    return pair_lengths(d.take(slice(0, -1)), d.take(slice(1, None)), spheres, eta)


def embedding_parts(a: Decoded, b: Decoded) -> tuple[np.ndarray, np.ndarray]:
    """(position part |d mu|^2 + |d sigma|^2, orientation part |d m|^2 + |d s|^2), (B,) each,
    of the squared embedding distance from each decoded sample of a to the same row of b."""
    return _parts(*_arrays(a), *_arrays(b))


def pair_lengths(a: Decoded, b: Decoded, spheres: Spheres | None = None,
                 eta: float | np.ndarray = 0.0) -> np.ndarray:  # fmt: skip
    """(B,) embedding lengths of the segments from each decoded sample of a to the same row of b."""
    P = a.mu.shape[1]
    if spheres is None:
        spheres = Spheres.empty(P)
    return _lengths(*_arrays(a), *_arrays(b), *sphere_arrays(spheres, etas(spheres, eta), P))


def _arrays(d: Decoded) -> tuple[np.ndarray, ...]:
    """mu, sigma, m, s as contiguous float arrays (the kernels' one signature)."""
    return tuple(np.ascontiguousarray(x, dtype=float) for x in (d.mu, d.sigma, d.m, d.s))


@njit(cache=True)
def _parts_at(a_mu, a_sigma, a_m, a_s, b_mu, b_sigma, b_m, b_s, i):
    """embedding_parts of row i."""
    pos = 0.0
    for j in range(a_mu.shape[1]):
        pos += (b_mu[i, j] - a_mu[i, j]) ** 2 + (b_sigma[i, j] - a_sigma[i, j]) ** 2
    ori = (b_s[i] - a_s[i]) ** 2
    for j in range(a_m.shape[1]):
        ori += (b_m[i, j] - a_m[i, j]) ** 2
    return pos, ori


@njit(cache=True)
def _parts(a_mu, a_sigma, a_m, a_s, b_mu, b_sigma, b_m, b_s):
    pos, ori = np.empty(len(a_s)), np.empty(len(a_s))
    for i in range(len(a_s)):
        pos[i], ori[i] = _parts_at(a_mu, a_sigma, a_m, a_s, b_mu, b_sigma, b_m, b_s, i)
    return pos, ori


@njit(cache=True)
def _lengths(a_mu, a_sigma, a_m, a_s, b_mu, b_sigma, b_m, b_s, centres, scale, eta):
    out = np.empty(len(a_s))
    for i in range(len(a_s)):
        pos, ori = _parts_at(a_mu, a_sigma, a_m, a_s, b_mu, b_sigma, b_m, b_s, i)
        out[i] = np.sqrt(factor_between(a_mu, b_mu, i, centres, scale, eta) * pos + ori)
    return out
