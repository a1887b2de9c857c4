"""Checks of a user's TCP pose before anything runs: inside the Panda's workspace, and near
enough to a skill's learned manifold to plan on it (model.manifold_tolerance: limits in the
skill's own terms). Each returns a one-line reason or None."""

from __future__ import annotations

import numpy as np

from model.manifold_tolerance import FAR_OFF, ManifoldTolerance, format_length, pose_errors

SHOULDER = np.array([0.0, 0.0, 0.333])  # m: the Panda's joint-2 axis above the base
REACH = 1.0  # m from the shoulder: no TCP pose of the arm is farther (sampled: 0.95 m)
TABLE_TOP_Z = 0.0  # m: the base stands on the table top (sim.panda_scene)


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


def manifold_problem(vae, tolerance: ManifoldTolerance, pose: np.ndarray) -> str | None:
    """Why a pose (P + Q values) is far off the learned manifold of `vae` (a NumpyVAE), or None:
    its reconstruction error through the encoder mean and the decoder, the better of q and -q,
    beyond the skill's `tolerance.far_off`."""
    P = vae.position_dim
    pose = np.asarray(pose, dtype=float)
    both = np.stack([pose, np.r_[pose[:P], -pose[P:]]])
    err, deg = pose_errors(vae, both)
    far = tolerance.far_off
    k = int(np.argmin(err / far.position + deg / far.degrees))
    if not far.exceeded(err[k], deg[k]):
        return None
    return (
        f"far off the skill's learned manifold (reconstruction error {format_length(err[k])}, "
        f"{deg[k]:.0f} deg; at most {far.describe()}, {FAR_OFF:.0f}x the skill's training "
        "errors)"
    )


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in p) + ")"
