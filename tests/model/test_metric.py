"""Induced metric: symmetric PSD on the latent grid, Jacobians against finite differences,
obstacle ambient metric, magnification factor."""

from __future__ import annotations

import copy

import numpy as np
import torch

from geometry.spheres import Spheres
from model.metric import (
    ambient_factor,
    induced_metric,
    magnification_factor,
    metric_jacobians,
)
from model.obstacle_width import AMBIENT_WIDTH


def test_metric_symmetric_psd_on_the_latent_grid(toy_trained):
    z = torch.as_tensor(toy_trained.grid(n=40), dtype=torch.float32)
    M = induced_metric(toy_trained.model, z).detach().double()
    assert M.shape == (len(z), 2, 2)
    assert torch.isfinite(M).all()
    scale = M.abs().amax(dim=(1, 2))
    asym = ((M - M.mT).abs().amax(dim=(1, 2)) / scale).max().item()
    eig = torch.linalg.eigvalsh(0.5 * (M + M.mT))
    worst = (eig[:, 0] / eig[:, 1]).min().item()
    print(f"\n{len(z)} grid points: max relative asymmetry {asym:.1e}, min eig/max eig {worst:.1e}")
    assert asym < 1e-5
    assert worst > -1e-5


def _fd_jacobians(model, z: torch.Tensor, step: float = 1e-6) -> dict[str, torch.Tensor]:
    """Central differences of the decoder outputs (mu, sigma, m, s = kappa^-1/2) in float64."""

    def f(zz):
        mu, sigma, m, kappa = model.decode(zz)
        return {"mu": mu, "sigma": sigma, "m": m, "s": torch.rsqrt(kappa)[..., None]}

    cols: dict[str, list[torch.Tensor]] = {k: [] for k in ("mu", "sigma", "m", "s")}
    for i in range(z.shape[-1]):
        dz = torch.zeros_like(z)
        dz[:, i] = step
        plus, minus = f(z + dz), f(z - dz)
        for k in cols:
            cols[k].append((plus[k] - minus[k]) / (2 * step))
    return {k: torch.stack(v, dim=-1) for k, v in cols.items()}


def test_jacobians_match_central_differences_float64(toy_trained):
    model = copy.deepcopy(toy_trained.model).double()
    rng = np.random.default_rng(1)
    on_data = toy_trained.codes[rng.choice(len(toy_trained.codes), 20, replace=False)]
    anywhere = toy_trained.grid(n=60)[rng.choice(3600, 20, replace=False)]
    z = torch.as_tensor(np.concatenate([on_data, anywhere]), dtype=torch.float64)
    J = metric_jacobians(model, z)
    with torch.no_grad():
        J_fd = _fd_jacobians(model, z)
        mu, sigma, m, kappa = model.decode(z)
        size = {"mu": mu, "sigma": sigma, "m": m, "s": torch.rsqrt(kappa)[..., None]}
    worst = {}
    for k in ("mu", "sigma", "m", "s"):
        err = (J[k] - J_fd[k]).flatten(1).norm(dim=1)
        ref = J_fd[k].flatten(1).norm(dim=1)
        rel = err / ref.clamp_min(1e-300)
        # where the output is flat (saturated sigma or kappa far off the data) the difference
        # quotient is rounding noise, about 1e-16 |f| / step: compare absolutely below 1e-6 |f|
        noise = 1e-6 * size[k].abs().amax(-1).clamp_min(1.0)
        rel = torch.where(ref > noise, rel, err)
        worst[k] = rel.max().item()
    print(
        "\nmax relative Jacobian error vs central differences:",
        {k: f"{v:.1e}" for k, v in worst.items()},
    )
    assert all(v < 1e-4 for v in worst.values()), worst

    # and M is assembled from them as J_mu^T J_mu + J_sigma^T J_sigma + J_m^T J_m + J_s^T J_s
    M = induced_metric(model, z)
    M_fd = sum(J_fd[k].mT @ J_fd[k] for k in ("mu", "sigma", "m", "s"))
    rel_M = ((M - M_fd).flatten(1).norm(dim=1) / M_fd.flatten(1).norm(dim=1)).max().item()
    print(f"max relative metric error vs finite differences: {rel_M:.1e}")
    assert rel_M < 1e-4


def test_obstacle_scales_only_the_position_part(toy_trained):
    model = copy.deepcopy(toy_trained.model).double()
    z = torch.as_tensor(toy_trained.codes[:50], dtype=torch.float64)
    J = metric_jacobians(model, z)
    pos = J["mu"].mT @ J["mu"] + J["sigma"].mT @ J["sigma"]
    ori = J["m"].mT @ J["m"] + J["s"].mT @ J["s"]
    x0 = J["mu_value"][0]
    eta, r = 10.0, 0.05
    obs = (Spheres.at_rest(x0[None].numpy(), r), eta)
    a = ambient_factor(J["mu_value"], *obs)
    d2 = ((J["mu_value"] - x0) ** 2).sum(-1)
    w = AMBIENT_WIDTH * r  # the bump's width (model.obstacle_width)
    assert torch.allclose(a, 1 + eta * torch.exp(-d2 / (2 * w**2)))
    assert abs(a[0].item() - (1 + eta)) < 1e-12
    M_obs = induced_metric(model, z, *obs)
    assert torch.allclose(M_obs, a[:, None, None] * pos + ori, rtol=1e-10, atol=0)
    far = Spheres.at_rest(x0[None].numpy() + 100.0, r)
    assert torch.allclose(induced_metric(model, z, far, eta), induced_metric(model, z),
                          rtol=1e-12)  # fmt: skip
    gain = (magnification_factor(model, z[:1], *obs) - magnification_factor(model, z[:1])).item()
    print(f"\nmagnification factor at the obstacle centre rises by {gain:.3f}")
    assert gain > 0.5  # log(1 + eta) = 2.4 if the position part dominates there


def test_magnification_factor_is_log_sqrt_det(toy_trained):
    z = torch.as_tensor(toy_trained.codes[:20], dtype=torch.float64)
    model = copy.deepcopy(toy_trained.model).double()
    M = induced_metric(model, z)
    mf = magnification_factor(model, z)
    assert torch.allclose(mf, 0.5 * torch.log(torch.linalg.det(M)), rtol=1e-9)


def test_functional_decoder_matches_decode(toy_trained):
    model = toy_trained.model
    params, f = model.functional_decoder()
    z = torch.as_tensor(toy_trained.grid(n=10), dtype=torch.float32)
    with torch.no_grad():
        for u, v in zip(f(params, z), model.decode(z), strict=True):
            assert torch.equal(u, v)
