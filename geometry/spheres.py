"""Spheres, the one obstacle type of every layer: arrays over K spheres of their centres, the
centres' velocities and accelerations, and their radii, in a P-dimensional space (P = 3 for the
robot's world; the toy skill's obstacles are circles, P = 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Spheres:
    """K spheres: position (K, P) m, velocity (K, P) m/s, acceleration (K, P) m/s^2, radius (K,)
    m. Arrays are shared, not copied: a sphere set handed on is not to be written."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    radius: np.ndarray

    @staticmethod
    def empty(dim: int = 3) -> Spheres:
        z = np.zeros((0, dim))
        return Spheres(z, z.copy(), z.copy(), np.zeros(0))

    @staticmethod
    def at_rest(position: np.ndarray, radius: np.ndarray | float) -> Spheres:
        """Spheres standing still at `position` (K, P) (or one centre (P,)) with `radius`."""
        p = np.atleast_2d(np.asarray(position, dtype=float))
        r = np.broadcast_to(np.asarray(radius, dtype=float), (len(p),)).copy()
        z = np.zeros_like(p)
        return Spheres(p, z, z.copy(), r)

    def __len__(self) -> int:
        return len(self.radius)

    def take(self, index: np.ndarray | list[int] | slice) -> Spheres:
        """The spheres at `index` (copies)."""
        return Spheres(self.position[index].copy(), self.velocity[index].copy(),
                       self.acceleration[index].copy(), self.radius[index].copy())  # fmt: skip

    def same_as(self, other: Spheres) -> bool:
        """Whether both hold the same spheres where they are now (positions and radii)."""
        return (len(self) == len(other) and np.array_equal(self.position, other.position)
                and np.array_equal(self.radius, other.radius))  # fmt: skip
