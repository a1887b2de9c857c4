"""The latent metric induced by the decoder (paper Sec. III and IV-B, docs/design.md section 3).

    M(z) = J_mu^T M_X J_mu + J_sigma^T M_X J_sigma + J_m^T J_m + J_s^T J_s,

J_* the Jacobians w.r.t. z of the decoded position mean mu (original units), position std sigma,
normalised quaternion mean m and orientation dispersion s = kappa^{-1/2} (the vMF's angular
spread scale: it grows off the data as kappa falls to eps_kappa). The ambient metric of positions
is a scalar field times the identity (paper Sec. IV-B), evaluated at mu(z):

    M_X(x) = (1 + sum_i eta_i exp(-|x - o_i|^2 / (2 r_i^2))) I_P,

and identity for quaternions. Jacobians are batched with torch.func (vmap of jacfwd).
Magnification factor = log sqrt det M(z).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import ArrayLike
from torch import Tensor
from torch.func import jacfwd, vmap

from model.vae import GeoVAE


@dataclass(frozen=True)
class Obstacles:
    """Spherical obstacles of the ambient metric: centres (K, P), radii (K,), eta (K,)."""

    centres: Tensor
    radii: Tensor
    eta: Tensor

    @staticmethod
    def of(
        centres: ArrayLike | Tensor,
        radii: ArrayLike | Tensor,
        eta: ArrayLike | Tensor,
        dtype: torch.dtype = torch.float32,
    ) -> Obstacles:
        """From array-likes; one radius or eta is used for every obstacle."""
        c = torch.as_tensor(np.asarray(centres), dtype=dtype)
        c = c.reshape(-1, c.shape[-1])
        k = c.shape[0]
        r = torch.as_tensor(radii, dtype=dtype).reshape(-1).expand(k)
        e = torch.as_tensor(eta, dtype=dtype).reshape(-1).expand(k)
        return Obstacles(c, r, e)


def ambient_factor(x: Tensor, obstacles: Obstacles | None) -> Tensor:
    """a(x) with M_X(x) = a(x) I: 1 + sum_i eta_i exp(-|x - o_i|^2 / (2 r_i^2)); x (..., P)."""
    if obstacles is None:
        return torch.ones(x.shape[:-1], dtype=x.dtype)
    c = obstacles.centres.to(x.dtype)
    d2 = ((x[..., None, :] - c) ** 2).sum(-1)
    r = obstacles.radii.to(x.dtype)
    return 1.0 + (obstacles.eta.to(x.dtype) * torch.exp(-0.5 * d2 / r**2)).sum(-1)


def _embedding(model: GeoVAE):
    """z (d,) -> (mu (P,), sigma (P,), m (Q,), s (1,)) with s = kappa^{-1/2}."""

    def f(z: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        mu, sigma, m, kappa = model.decode(z)
        return mu, sigma, m, torch.rsqrt(kappa)[..., None]

    return f


def metric_jacobians(model: GeoVAE, z: Tensor) -> dict[str, Tensor]:
    """Batched Jacobians of the embedding at z (B, d): keys mu (B,P,d), sigma (B,P,d),
    m (B,Q,d), s (B,1,d), and the decoded values mu_value (B,P) used by the ambient metric."""
    f = _embedding(model)
    with warnings.catch_warnings():  # torch's own forward-AD set-up, on first use only
        warnings.filterwarnings(
            "ignore", message=".*torch.jit.script.*", category=DeprecationWarning
        )
        J_mu, J_sigma, J_m, J_s = vmap(jacfwd(f))(z)
    with torch.no_grad():
        mu_value = model.decode(z)[0]
    return {"mu": J_mu, "sigma": J_sigma, "m": J_m, "s": J_s, "mu_value": mu_value}


def induced_metric(model: GeoVAE, z: Tensor, obstacles: Obstacles | None = None) -> Tensor:
    """M(z), shape (B, d, d) for z (B, d): a sum of Gram matrices J^T J times positive factors,
    so symmetric positive semi-definite (up to rounding; not re-symmetrised)."""
    J = metric_jacobians(model, z)
    a = ambient_factor(J["mu_value"], obstacles)[:, None, None]
    pos = J["mu"].mT @ J["mu"] + J["sigma"].mT @ J["sigma"]
    ori = J["m"].mT @ J["m"] + J["s"].mT @ J["s"]
    return a * pos + ori


def magnification_factor(model: GeoVAE, z: Tensor, obstacles: Obstacles | None = None) -> Tensor:
    """log sqrt det M(z), shape (B,); -inf where M is singular."""
    return 0.5 * torch.linalg.slogdet(induced_metric(model, z, obstacles)).logabsdet


@torch.no_grad()
def variance_measure(model: GeoVAE, z: Tensor) -> Tensor:
    """Uncertainty shown in paper Fig. 5 (left): sum of the position std (original units) plus
    the orientation dispersion kappa^{-1/2}, shape (B,)."""
    _, sigma, _, kappa = model.decode(z)
    return sigma.sum(-1) + torch.rsqrt(kappa)
