"""The TCP pose, the one pose type of every layer: a float array of 7, the position (m) then the
orientation as a unit quaternion (w, x, y, z); N poses (a path, a demonstration) are (N, 7).
Scenario files, paths, plans, logs and summaries all hold poses so; `q` and `-q` are the same
orientation."""

from __future__ import annotations

import numpy as np

Pose = np.ndarray  # (7,): x, y, z, qw, qx, qy, qz


def pose(position: np.ndarray, quat: np.ndarray) -> Pose:
    """The pose of a position (3,) and a (w, x, y, z) quaternion (4,)."""
    return np.concatenate([np.asarray(position, dtype=float), np.asarray(quat, dtype=float)])

