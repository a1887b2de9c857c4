"""The latent metric induced by the decoder (paper Sec. III and IV-B, docs/design.md section 3).

    M(z) = J_mu^T M_X J_mu + J_sigma^T M_X J_sigma + J_m^T J_m + J_s^T J_s,

J_* the Jacobians w.r.t. z of the decoded position mean mu (original units), position std sigma,
normalised quaternion mean m and orientation dispersion s = kappa^{-1/2} (the vMF's angular
spread scale: it grows off the data as kappa falls to eps_kappa). The ambient metric of positions
is a scalar field times the identity (paper Sec. IV-B), evaluated at mu(z):

    M_X(x) = (1 + sum_i eta_i exp(-|x - o_i|^2 / (2 w_i^2))) I_P,  w_i = AMBIENT_WIDTH r_i,

and identity for quaternions. Jacobians are batched with torch.func (vmap of jacfwd).
Magnification factor = log sqrt det M(z).
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
from torch import Tensor
from torch.func import jacfwd, vmap

from geometry.spheres import Spheres
from model.obstacle_width import AMBIENT_WIDTH
from model.vae import GeoVAE


def ambient_factor(x: Tensor, spheres: Spheres | None = None,
                   eta: float | np.ndarray = 0.0) -> Tensor:  # fmt: skip
    """a(x) with M_X(x) = a(x) I: 1 + sum_i eta_i exp(-|x - o_i|^2 / (2 w_i^2)) (paper eq. 14),
    w_i = AMBIENT_WIDTH r_i; x (..., P), the spheres' centres o_i and radii r_i, each with its
    eta_i (one eta for all, or one each)."""
    if spheres is None or len(spheres) == 0:
        return torch.ones(x.shape[:-1], dtype=x.dtype)
    c = torch.as_tensor(np.asarray(spheres.position), dtype=x.dtype)
    r = torch.as_tensor(np.asarray(spheres.radius), dtype=x.dtype)
    e = torch.as_tensor(np.broadcast_to(np.asarray(eta, dtype=float), (len(spheres),)).copy(),
                        dtype=x.dtype)  # fmt: skip
    d2 = ((x[..., None, :] - c) ** 2).sum(-1)
    return 1.0 + (e * torch.exp(-0.5 * d2 / (AMBIENT_WIDTH * r) ** 2)).sum(-1)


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


def induced_metric(model: GeoVAE, z: Tensor, spheres: Spheres | None = None,
                   eta: float | np.ndarray = 0.0) -> Tensor:  # fmt: skip
    """M(z), shape (B, d, d) for z (B, d), with the ambient metric of `spheres` (each with its
    eta): a sum of Gram matrices J^T J times positive factors, so symmetric positive
    semi-definite (up to rounding; not re-symmetrised)."""
    J = metric_jacobians(model, z)
    a = ambient_factor(J["mu_value"], spheres, eta)[:, None, None]
    pos = J["mu"].mT @ J["mu"] + J["sigma"].mT @ J["sigma"]
    ori = J["m"].mT @ J["m"] + J["s"].mT @ J["s"]
    return a * pos + ori


def magnification_factor(model: GeoVAE, z: Tensor, spheres: Spheres | None = None,
                         eta: float | np.ndarray = 0.0) -> Tensor:  # fmt: skip
    """log sqrt det M(z), shape (B,); -inf where M is singular."""
    return 0.5 * torch.linalg.slogdet(induced_metric(model, z, spheres, eta)).logabsdet


@torch.no_grad()
def variance_measure(model: GeoVAE, z: Tensor) -> Tensor:
    """Uncertainty shown in paper Fig. 5 (left): sum of the position std (original units) plus
    the orientation dispersion kappa^{-1/2}, shape (B,)."""
    _, sigma, _, kappa = model.decode(z)
    return sigma.sum(-1) + torch.rsqrt(kappa)
