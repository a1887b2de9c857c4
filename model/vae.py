"""The VAE on R^P x S^Q of paper Sec. III (docs/design.md section 3).

Generative model: p(z) = N(0, I_d),
    p(x, q | z) = N(x | mu(z), diag sigma^2(z))
                  * (1/2 vMF(q | m(z), k(z)) + 1/2 vMF(q | -m(z), k(z))).
One decoder MLP gives the position mean and the unnormalised quaternion mean (m = normalised).
The uncertainty comes from two RBF networks on k-means centres of the encoded training data:
    1 / sigma^2(z) = W phi(z) + eps_precision,   k(z) = W' phi(z) + eps_kappa,   W, W' >= 0,
with phi_k(z) = exp(-|z - c_k|^2 / h^2) + f exp(-|z - c_k|^2 / H^2): two global bandwidths
(training.rbf_bandwidth), a narrow h for valleys as wide as the data and a wide H with a small
weight f. A few h off the data sigma is already ~f^{-1/2} times its value on the data; it keeps
growing over the scale H, and only beyond ~6 H does phi -> 0 and sigma saturate at
eps_precision^{-1/2} (k at eps_kappa). Before the RBF networks are fitted (training
phase 1) sigma and k are two fixed global scalars.

Antipodal encoding: the true posterior is the same for q and -q (the likelihood is even in q), so
a free encoder is pulled to merge the two copies of the doubled data into one (measured on
toy_jc with a plain MLP encoder: the codes of q and -q of a pose 0.01 apart, the codes spread
over about 4). An encoder that is merely odd in q (mu_z(x, -q) = -mu_z(x, q)) separates them
only where the codes stay away from the origin; on grasp it put the poses where the demos meet
at the origin, 17% of the poses within one RBF bandwidth of their mirror. So the sign is made
explicit: s = sign(q . q_ref), with q_ref the skill's mean orientation (model.orientation_sign,
set by training), and
    mu_z(x, q) = s * (c + softplus(f_1(x, s q)), f_2..d(x, s q)),  logvar_z = f_lv(x, s q),
so q and -q encode to z and -z, the q with s = +1 in the half-plane z_1 > c and the others in
z_1 < -c: the two clusters of the paper, mirrored through the origin, at least 2c apart
(c = model.cluster_offset), each of which decodes to the orientation.

Positions are normalised inside the module: x_n = (x - pos_mean) / pos_scale, with one isotropic
scale (pos_scale has P equal entries) so that the normalised Gaussian likelihood weighs every axis
like the Euclidean position error does. `encode` takes and `decode` returns ORIGINAL units.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import torch
from torch import Tensor, nn

from model.vmf import antipodal_log_density

DecodeOut = tuple[Tensor, Tensor, Tensor, Tensor]


def _mlp(widths: Sequence[int]) -> nn.Sequential:
    """tanh MLP (smooth, so the decoder Jacobians of the metric are well defined everywhere)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(widths)):
        layers.append(nn.Linear(a, b))
        if i < len(widths) - 2:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def inverse_softplus(y: float) -> float:
    """x with softplus(x) = y (y > 0)."""
    return float(torch.log(torch.expm1(torch.tensor(float(y), dtype=torch.float64))))


class GeoVAE(nn.Module):
    """VAE with Gaussian positions and antipodal vMF orientations; see the module docstring."""

    def __init__(
        self,
        position_dim: int,
        orientation_dim: int,
        latent_dim: int = 2,
        hidden: Sequence[int] = (200, 100),
        eps_precision: float = 1e-12,
        eps_kappa: float = 1e-2,
        n_centres: int = 0,
        cluster_offset: float = 1.0,
    ) -> None:
        super().__init__()
        self.position_dim = P = int(position_dim)
        self.orientation_dim = Q = int(orientation_dim)
        self.latent_dim = d = int(latent_dim)
        self.hidden = tuple(int(h) for h in hidden)
        self.eps_precision = float(eps_precision)
        self.eps_kappa = float(eps_kappa)
        self.cluster_offset = float(cluster_offset)
        self.encoder = _mlp([P + Q, *self.hidden, 2 * d])
        self.decoder = _mlp([d, *reversed(self.hidden), P + Q])
        with torch.no_grad():  # start with a narrow posterior (std ~0.1), not the prior's
            last = self.encoder[-1]
            last.weight[d:].mul_(0.1)
            last.bias[d:].fill_(2.0 * math.log(0.1))
        self.register_buffer("pos_mean", torch.zeros(P))
        self.register_buffer("pos_scale", torch.ones(P))
        self.register_buffer("orientation_ref", torch.eye(Q)[0])  # q_ref, set by training
        # phase 1: fixed global position sigma and vMF kappa (normalised units); see training.py
        self.register_buffer("log_sigma0", torch.zeros(()))
        self.register_buffer("log_kappa0", torch.zeros(()))
        self.set_rbf(torch.zeros(n_centres, d), 1.0, 1.0, 1.0)

    # ---- RBF uncertainty networks -------------------------------------------------------------

    def set_rbf(
        self,
        centres: Tensor,
        bandwidth: float,
        precision_scale: float,
        kappa_scale: float,
        wide_bandwidth: float = 1.0,
        wide_weight: float = 0.0,
    ) -> None:
        """Install the centres and bandwidths; W = scale * softplus(raw), starting at scale."""
        K = centres.shape[0]
        dtype = self.pos_mean.dtype
        self.n_centres = K
        self.register_buffer("rbf_centres", centres.detach().to(dtype).clone())
        self.register_buffer("rbf_bandwidth", torch.tensor(float(bandwidth), dtype=dtype))
        self.register_buffer("rbf_wide_bandwidth", torch.tensor(float(wide_bandwidth), dtype=dtype))
        self.register_buffer("rbf_wide_weight", torch.tensor(float(wide_weight), dtype=dtype))
        self.register_buffer("precision_scale", torch.tensor(float(precision_scale), dtype=dtype))
        self.register_buffer("kappa_scale", torch.tensor(float(kappa_scale), dtype=dtype))
        raw = inverse_softplus(1.0)
        self.precision_raw = nn.Parameter(torch.full((self.position_dim, K), raw, dtype=dtype))
        self.kappa_raw = nn.Parameter(torch.full((K,), raw, dtype=dtype))

    @property
    def rbf_fitted(self) -> bool:
        return self.n_centres > 0

    def rbf_features(self, z: Tensor) -> Tensor:
        """phi_k(z) = exp(-|z - c_k|^2 / h^2) + f exp(-|z - c_k|^2 / H^2), shape (..., K): a
        narrow kernel (h) that shapes the valleys along the data and a wide one (H, small weight
        f) that keeps sigma growing, so the metric large, far across the latent box."""
        d2 = ((z[..., None, :] - self.rbf_centres) ** 2).sum(-1)
        narrow = torch.exp(-d2 / self.rbf_bandwidth**2)
        return narrow + self.rbf_wide_weight * torch.exp(-d2 / self.rbf_wide_bandwidth**2)

    def rbf_weights(self) -> tuple[Tensor, Tensor]:
        """W (P, K) and W' (K,), both >= 0 via softplus."""
        return (
            self.precision_scale * torch.nn.functional.softplus(self.precision_raw),
            self.kappa_scale * torch.nn.functional.softplus(self.kappa_raw),
        )

    def means_parameters(self) -> list[nn.Parameter]:
        """Encoder and decoder: everything trained in phase 1."""
        return [*self.encoder.parameters(), *self.decoder.parameters()]

    def rbf_parameters(self) -> list[nn.Parameter]:
        return [self.precision_raw, self.kappa_raw]

    # ---- encoder / decoder --------------------------------------------------------------------

    def normalise_position(self, x: Tensor) -> Tensor:
        return (x - self.pos_mean) / self.pos_scale

    def hemisphere(self, q: Tensor) -> Tensor:
        """s = sign(q . q_ref) in {-1, +1}, shape (..., 1) (+1 on the measure-zero tie)."""
        dot = (q * self.orientation_ref).sum(-1, keepdim=True)
        return torch.where(dot >= 0, 1.0, -1.0).to(q.dtype)

    def encode(self, x: Tensor, q: Tensor) -> tuple[Tensor, Tensor]:
        """q(z | x, q) = N(mu_z, diag exp(logvar_z)); x in original units, q unit (..., Q).

        mu_z = s (c + softplus(f_1), f_2..d) and logvar_z = f_lv of the MLP f on (x, s q),
        s = hemisphere(q): q and -q encode to z and -z, in the two half-planes |z_1| > c (the
        two clusters of the paper); see the module docstring.
        """
        s = self.hemisphere(q)
        h = self.encoder(torch.cat([self.normalise_position(x), s * q], dim=-1))
        f_mu, logvar = h.split(self.latent_dim, dim=-1)
        first = self.cluster_offset + torch.nn.functional.softplus(f_mu[..., :1])
        return s * torch.cat([first, f_mu[..., 1:]], dim=-1), logvar

    def decode_normalised(self, z: Tensor) -> DecodeOut:
        """(mu_n, sigma_n, m, kappa) with positions in normalised units; any leading shape."""
        out = self.decoder(z)
        mu_n, u = out.split([self.position_dim, self.orientation_dim], dim=-1)
        m = u / torch.linalg.vector_norm(u, dim=-1, keepdim=True)
        sigma_n, kappa = self.uncertainty_normalised(z)
        return mu_n, sigma_n.expand(mu_n.shape), m, kappa.expand(mu_n.shape[:-1])

    def uncertainty_normalised(self, z: Tensor) -> tuple[Tensor, Tensor]:
        """(sigma_n (..., P), kappa (...)) from the RBF networks, or the phase-1 global values
        (broadcastable shapes) before the RBF networks are fitted."""
        if not self.rbf_fitted:
            return torch.exp(self.log_sigma0)[None], torch.exp(self.log_kappa0)
        return self.uncertainty_from_features(self.rbf_features(z))

    def uncertainty_from_features(self, phi: Tensor) -> tuple[Tensor, Tensor]:
        """(sigma_n (..., P), kappa (...)) from RBF features phi (..., K)."""
        W, W_k = self.rbf_weights()
        sigma_n = torch.rsqrt(phi @ W.T + self.eps_precision)
        kappa = phi @ W_k + self.eps_kappa
        return sigma_n, kappa

    def decode(self, z: Tensor) -> DecodeOut:
        """(mu_x, sigma_x, m_q, kappa) with mu_x, sigma_x in ORIGINAL position units.

        Works for z of shape (d,) as well as (..., d), so it is the pure function that
        torch.func (jacfwd, vmap) differentiates: see `decoder_function`.
        """
        mu_n, sigma_n, m, kappa = self.decode_normalised(z)
        return mu_n * self.pos_scale + self.pos_mean, sigma_n * self.pos_scale, m, kappa

    def decoder_function(self) -> Callable[[Tensor], DecodeOut]:
        """z (d,) -> decode(z): a closure for torch.func.jacfwd / vmap (no in-place state)."""
        return self.decode

    def functional_decoder(
        self,
    ) -> tuple[dict[str, Tensor], Callable[[dict[str, Tensor], Tensor], DecodeOut]]:
        """(params_and_buffers, f) with f(params_and_buffers, z) = decode(z), parameters explicit
        (torch.func.functional_call), e.g. for vmap over z with detached copied weights."""
        state = {k: v.detach() for k, v in (*self.named_parameters(), *self.named_buffers())}

        def f(params: dict[str, Tensor], z: Tensor) -> DecodeOut:
            return torch.func.functional_call(self, params, (z,), strict=False, tie_weights=False)

        return state, f

    def forward(self, z: Tensor) -> DecodeOut:
        """decode(z) (so torch.func.functional_call can call the module)."""
        return self.decode(z)

    # ---- likelihood terms (normalised position units) -----------------------------------------

    def log_px(self, x_n: Tensor, mu_n: Tensor, sigma_n: Tensor) -> Tensor:
        """log N(x_n | mu_n, diag sigma_n^2), summed over the P axes."""
        r = (x_n - mu_n) / sigma_n
        return (-0.5 * r**2 - torch.log(sigma_n) - 0.9189385332046727).sum(-1)

    def log_pq(self, q: Tensor, m: Tensor, kappa: Tensor) -> Tensor:
        """Antipodal vMF mixture log-likelihood (docs/design.md section 3)."""
        return antipodal_log_density(q, m, kappa)
