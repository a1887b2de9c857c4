"""Paper Fig. 5: the variance measure and the magnification factor over the latent box, with the
encoded demonstrations on top."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure  # the object API: no pyplot, no display needed

from geometry.spheres import Spheres
from model.atomic_file import atomic_target
from model.dataset import DemoDataset
from model.metric import magnification_factor, variance_measure
from model.vae import GeoVAE


@torch.no_grad()
def encode_dataset(model: GeoVAE, ds: DemoDataset, both_signs: bool = True) -> np.ndarray:
    """Encoder means of the dataset rows (and of their -q copies): (N or 2N, d)."""
    x = torch.as_tensor(ds.position, dtype=torch.float32)
    q = torch.as_tensor(ds.orientation, dtype=torch.float32)
    z = model.encode(x, q)[0]
    if both_signs:
        z = torch.cat([z, model.encode(x, -q)[0]])
    return z.numpy()


def latent_grid(z_data: np.ndarray, n: int = 80, margin: float = 0.3) -> tuple[np.ndarray, ...]:
    """A square n x n grid over the box of the encoded data plus `margin` of its size."""
    lo, hi = z_data.min(0), z_data.max(0)
    pad = margin * (hi - lo).max()
    g0 = np.linspace(lo[0] - pad, hi[0] + pad, n)
    g1 = np.linspace(lo[1] - pad, hi[1] + pad, n)
    Z0, Z1 = np.meshgrid(g0, g1)
    return Z0, Z1, np.stack([Z0.ravel(), Z1.ravel()], axis=1)


def plot_latent(model: GeoVAE, ds: DemoDataset, out: Path, title: str = "") -> Path:
    """Write the two panels of paper Fig. 5 to `out` (PNG)."""
    z_data = encode_dataset(model, ds)
    Z0, Z1, grid = latent_grid(z_data)
    zt = torch.as_tensor(grid, dtype=torch.float32)
    var = variance_measure(model, zt).numpy().reshape(Z0.shape)
    chunks = [magnification_factor(model, c).detach().numpy() for c in torch.split(zt, 1024)]
    mag = np.concatenate(chunks).reshape(Z0.shape)
    fig = Figure(figsize=(11, 4.6), constrained_layout=True)
    axes = fig.subplots(1, 2)
    n = len(ds.demo)
    groups = ds.group if ds.group is not None else np.zeros(n, dtype=int)
    colour = np.concatenate([groups, groups])
    for ax, field, name in ((axes[0], np.log10(var), "log10 variance measure"),
                            (axes[1], mag, "magnification factor log sqrt det M(z)")):  # fmt: skip
        im = ax.pcolormesh(Z0, Z1, field, shading="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, shrink=0.85)
        ax.scatter(z_data[:, 0], z_data[:, 1], s=3, c=colour, cmap="autumn", edgecolors="none")
        ax.set_title(name)
        ax.set_xlabel("z1")
        ax.set_ylabel("z2")
        ax.set_aspect("equal")
    fig.suptitle(title or "latent space: encoded demonstrations (q and -q) on the learned metric")
    out = Path(out)
    with atomic_target(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    return out


def plot_geodesic(
    model: GeoVAE,
    ds: DemoDataset,
    latent_curve: np.ndarray,
    out: Path,
    spheres: Spheres | None = None,
    eta: float | np.ndarray = 0.0,
    title: str = "",
) -> Path:
    """Paper Fig. 7 (left): the magnification factor (with the obstacles' ambient metric), the
    encoded demonstrations, the geodesic's latent curve, and each obstacle mapped into the latent
    space (the outline of the latent points whose decoded position lies inside it)."""
    z_data = encode_dataset(model, ds)
    Z0, Z1, grid = latent_grid(np.concatenate([z_data, latent_curve]), n=120)
    zt = torch.as_tensor(grid, dtype=torch.float32)
    chunks = [magnification_factor(model, c, spheres, eta).detach().numpy()
              for c in torch.split(zt, 1024)]  # fmt: skip
    mag = np.concatenate(chunks).reshape(Z0.shape)
    fig = Figure(figsize=(6.4, 5.2), constrained_layout=True)
    ax = fig.subplots()
    im = ax.pcolormesh(Z0, Z1, mag, shading="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, shrink=0.85, label="log sqrt det M(z)")
    ax.scatter(z_data[:, 0], z_data[:, 1], s=2, c="white", alpha=0.5, edgecolors="none")
    if spheres is not None and len(spheres):
        with torch.no_grad():
            mu = model.decode(zt)[0].numpy()
        for c, r in zip(spheres.position, spheres.radius, strict=True):
            inside = np.linalg.norm(mu - c, axis=1).reshape(Z0.shape) / r
            ax.contour(Z0, Z1, inside, levels=[1.0], colors="red", linewidths=1.5)
    ax.plot(latent_curve[:, 0], latent_curve[:, 1], color="orange", lw=2, label="geodesic")
    ax.plot(*latent_curve[0], "o", color="orange")
    ax.plot(*latent_curve[-1], "s", color="orange")
    ax.set_xlabel("z1")
    ax.set_ylabel("z2")
    ax.set_aspect("equal")
    ax.legend(loc="upper right")
    ax.set_title(title or "geodesic on the learned metric (obstacles in red)")
    out = Path(out)
    with atomic_target(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    return out
