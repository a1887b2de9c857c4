"""The figures of a run folder, drawn from its summary and log (matplotlib, no display needed):

- `latent.png` (geodesic runs): the skill's magnification factor with the encoded
  demonstrations, the geodesics the controller switched to (coloured by time) and each
  obstacle's latent footprint at the same moments (the latent points whose decoded position lies
  inside the obstacle), as paper Fig. 7 (left);
- `clearance.png`: the smallest link-obstacle distance against time, with the safety margin;
- `tracking.png`: the TCP's distance from the commanded pose (position and orientation);
- `torques.png`: each joint's torque as a share of its limit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from controller.quaternion import quat_angle
from model.atomic_file import atomic_target

DPI = 100


def _save(fig: Figure, out: Path) -> Path:
    with atomic_target(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=DPI)
    return out


def clearance_figure(summary: dict[str, Any], log: dict[str, np.ndarray], out: Path) -> Path:
    t, d = log["time"], log["clearance"]
    fig = Figure(figsize=(7, 3.2), constrained_layout=True)
    ax = fig.subplots()
    finite = np.isfinite(d)
    if finite.any():
        ax.plot(t[finite], d[finite], lw=1.2, label="smallest link-obstacle distance")
    ax.axhline(summary["safety_margin_m"], color="red", ls="--", lw=1, label="safety margin")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance (m)")
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="upper right")
    ax.set_title(f"{summary['scenario']}: clearance (pairs within the influence distance)")
    return _save(fig, out)


def tracking_figure(summary: dict[str, Any], log: dict[str, np.ndarray], out: Path) -> Path:
    t, cmd, tcp = log["time"], log["command_pose"], log["tcp_pose"]
    pos_mm = 1e3 * np.linalg.norm(cmd[:, :3] - tcp[:, :3], axis=1)
    ang_deg = np.degrees(quat_angle(cmd[:, 3:], tcp[:, 3:]))
    fig = Figure(figsize=(7, 3.2), constrained_layout=True)
    ax = fig.subplots()
    ax.plot(t, pos_mm, lw=1.2, label="position (mm)")
    ax.plot(t, ang_deg, lw=1.2, label="orientation (deg)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tracking error")
    ax.legend(loc="upper right")
    ax.set_title(f"{summary['scenario']}: TCP against the commanded pose")
    return _save(fig, out)


def torque_figure(
    summary: dict[str, Any], log: dict[str, np.ndarray], limits: np.ndarray, out: Path
) -> Path:
    t, tau = log["time"], log["tau"]
    fig = Figure(figsize=(7, 3.6), constrained_layout=True)
    ax = fig.subplots()
    cmap = colormaps["tab10"]
    for j in range(tau.shape[1]):
        ax.plot(t, tau[:, j] / limits[j], lw=1, color=cmap(j), label=f"joint {j + 1}")
    for y in (-1.0, 1.0):
        ax.axhline(y, color="red", ls="--", lw=1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("torque / limit")
    ax.set_ylim(-1.1, 1.1)
    ax.legend(loc="lower right", ncol=4, fontsize=7)
    ax.set_title(f"{summary['scenario']}: joint torques against their limits (red)")
    return _save(fig, out)


def latent_figure(
    summary: dict[str, Any], log: dict[str, np.ndarray], skill: str, out: Path
) -> Path | None:
    """Paper Fig. 7 (left) for the run; None when the run has no geodesics."""
    curves, steps = log.get("latent_curves"), log.get("latent_curve_step")
    if curves is None or steps is None or len(curves) == 0:
        return None
    import torch

    from app.model_cli import PRETRAINED_DIR
    from model.checkpoint import load_checkpoint
    from model.dataset import load_dataset
    from model.metric import magnification_factor
    from model.plots import encode_dataset, latent_grid

    model = load_checkpoint(PRETRAINED_DIR / f"{skill}.pt")[0]
    z_data = encode_dataset(model, load_dataset(PRETRAINED_DIR / f"{skill}.npz"))
    # both half-planes: a re-plan may take the other one (q and -q are the same pose)
    Z0, Z1, grid = latent_grid(np.concatenate([z_data, curves.reshape(-1, 2)]), n=140, margin=0.05)
    zt = torch.as_tensor(grid, dtype=torch.float32)
    with torch.no_grad():
        mu = np.concatenate([model.decode(c)[0].numpy() for c in torch.split(zt, 2048)])
    mag = np.concatenate([magnification_factor(model, c).detach().numpy()
                          for c in torch.split(zt, 1024)]).reshape(Z0.shape)  # fmt: skip
    fig = Figure(figsize=(8.0, 5.4), constrained_layout=True)
    ax = fig.subplots()
    im = ax.pcolormesh(Z0, Z1, mag, shading="auto", cmap="gray")
    fig.colorbar(im, ax=ax, shrink=0.8, label="log sqrt det M(z) (no obstacles)")
    ax.scatter(z_data[:, 0], z_data[:, 1], s=1, c="white", alpha=0.3, edgecolors="none")
    t_end = max(float(log["time"][-1]), 1e-9)
    cmap = colormaps["plasma"]
    obs, radius = log["obstacle_position"], np.asarray(summary.get("obstacle_radius_m", []))
    for k, (step, curve) in enumerate(zip(steps, curves, strict=True)):
        colour = cmap(float(log["time"][step]) / t_end)
        ax.plot(curve[:, 0], curve[:, 1], color=colour, lw=2.0 if k == len(steps) - 1 else 0.8)
        if len(radius) and k % max(1, len(steps) // 8) == 0:  # footprints at a few moments
            for c, r in zip(obs[step], radius, strict=True):
                inside = np.linalg.norm(mu - c, axis=1).reshape(Z0.shape) / r
                if inside.min() < 1.0:
                    ax.contour(Z0, Z1, inside, levels=[1.0], colors=[colour], linewidths=1.2)
    ax.plot(*curves[0][0], "o", color="cyan", label="start")
    ax.plot(*curves[-1][-1], "s", color="cyan", label="goal")
    sm = _time_scale(cmap, t_end)
    fig.colorbar(sm, ax=ax, shrink=0.8, label="time (s): geodesics and obstacle footprints")
    ax.set_xlabel("z1")
    ax.set_ylabel("z2")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{summary['scenario']}: geodesics and obstacles, latent space")
    return _save(fig, out)


def _time_scale(cmap, t_end: float):
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    return ScalarMappable(norm=Normalize(0.0, t_end), cmap=cmap)


def write_figures(
    out_dir: Path, summary: dict[str, Any], log: dict[str, np.ndarray], torque_limits: np.ndarray
) -> list[Path]:
    """Draw every figure the run has data for into `out_dir`; returns their paths."""
    out_dir = Path(out_dir)
    made = [
        clearance_figure(summary, log, out_dir / "clearance.png"),
        tracking_figure(summary, log, out_dir / "tracking.png"),
        torque_figure(summary, log, torque_limits, out_dir / "torques.png"),
    ]
    if summary.get("skill"):
        latent = latent_figure(summary, log, summary["skill"], out_dir / "latent.png")
        if latent is not None:
            made.insert(0, latent)
    return made
