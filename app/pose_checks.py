"""Checks of a user's TCP pose before anything runs: inside the Panda's workspace, and near
enough to a skill's learned manifold to plan on it. Each returns a one-line reason or None."""

from __future__ import annotations

import numpy as np

SHOULDER = np.array([0.0, 0.0, 0.333])  # m: the Panda's joint-2 axis above the base
REACH = 1.0  # m from the shoulder: no TCP pose of the arm is farther (sampled: 0.95 m)
TABLE_TOP_Z = 0.0  # m: the base stands on the table top (sim.panda_scene)

# Far off the manifold: reconstruction errors 3x the worst demonstration pose of the shipped
# skills (32 mm, 10 deg) and 5x the planner's warning (20 mm, 10 deg; planner.geodesic).
FAR_OFF_M = 0.10
FAR_OFF_DEG = 45.0


def workspace_problem(position: np.ndarray) -> str | None:
    """Why a TCP position (3,) cannot be reached, or None."""
    p = np.asarray(position, dtype=float)
    if p[2] < TABLE_TOP_Z:
        return f"position {_fmt(p)} is outside the workspace (below the table top, z < 0)"
    r = float(np.linalg.norm(p - SHOULDER))
    if r > REACH:
        return (
            f"position {_fmt(p)} is outside the workspace ({r:.2f} m from the shoulder, "
            f"reach {REACH} m)"
        )
    return None


def manifold_problem(vae, pose: np.ndarray) -> str | None:
    """Why a pose (P + Q values) is far off the learned manifold of `vae` (a NumpyVAE), or None.

    The reconstruction error through the encoder mean and the decoder, the better of q and -q."""
    P = vae.position_dim
    pose = np.asarray(pose, dtype=float)
    x = np.stack([pose[:P], pose[:P]])
    q = np.stack([pose[P:], -pose[P:]])
    d = vae.decode(vae.encode(x, q))
    err_m = np.linalg.norm(d.mu - x, axis=1)
    c = np.minimum(1.0, np.abs(np.sum(d.m * q, axis=1)))
    err_deg = np.degrees((2.0 if q.shape[1] == 4 else 1.0) * np.arccos(c))
    k = int(np.argmin(err_m / FAR_OFF_M + err_deg / FAR_OFF_DEG))
    if err_m[k] <= FAR_OFF_M and err_deg[k] <= FAR_OFF_DEG:
        return None
    return (
        f"far off the skill's learned manifold (reconstruction error {1e3 * err_m[k]:.0f} mm, "
        f"{err_deg[k]:.0f} deg; at most {1e3 * FAR_OFF_M:.0f} mm and {FAR_OFF_DEG:.0f} deg)"
    )


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in p) + ")"
