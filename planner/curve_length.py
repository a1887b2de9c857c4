"""Riemannian length of a sampled latent curve, the discrete form of the curve length under the
induced metric (paper Sec. IV): the sum over consecutive samples of the embedding distance

    sqrt(a(mu_mid) (|d mu|^2 + |d sigma|^2) + |d m|^2 + |d s|^2),

the same split as the graph's edge weights (planner.latent_graph), a the obstacles' ambient
factor at the segment's mean decoded position.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.ambient import Sphere, ambient_factor
from planner.numpy_vae import Decoded


def segment_lengths(d: Decoded, spheres: Sequence[Sphere] = ()) -> np.ndarray:
    """(B-1,) embedding lengths of the segments between B consecutive decoded samples."""
    return pair_lengths(d.take(slice(0, -1)), d.take(slice(1, None)), spheres)


def embedding_parts(a: Decoded, b: Decoded) -> tuple[np.ndarray, np.ndarray]:
    """(position part |d mu|^2 + |d sigma|^2, orientation part |d m|^2 + |d s|^2), (B,) each,
    of the squared embedding distance from each decoded sample of a to the same row of b."""
    pos = ((b.mu - a.mu) ** 2).sum(1) + ((b.sigma - a.sigma) ** 2).sum(1)
    ori = ((b.m - a.m) ** 2).sum(1) + (b.s - a.s) ** 2
    return pos, ori


def pair_lengths(a: Decoded, b: Decoded, spheres: Sequence[Sphere] = ()) -> np.ndarray:
    """(B,) embedding lengths of the segments from each decoded sample of a to the same row of b."""
    pos, ori = embedding_parts(a, b)
    f = ambient_factor(0.5 * (a.mu + b.mu), spheres) if spheres else 1.0
    return np.sqrt(f * pos + ori)
