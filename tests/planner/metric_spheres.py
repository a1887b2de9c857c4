"""Spheres of the planner's metric, written in tests as (centre, radius, eta) triples."""

from __future__ import annotations

import numpy as np

from geometry.spheres import Spheres


def metric(*items: tuple) -> tuple[Spheres, np.ndarray]:
    """(Spheres, eta (K,)) of (centre (P,), radius, eta) triples."""
    if not items:
        return Spheres.empty(), np.zeros(0)
    centres = np.array([np.asarray(c, dtype=float) for c, _, _ in items])
    return (Spheres.at_rest(centres, np.array([r for _, r, _ in items], dtype=float)),
            np.array([e for _, _, e in items], dtype=float))  # fmt: skip
