"""A numpy copy of a trained VAE's encoder mean and decoder (float64), for the planner's run time.

The planner decodes spline samples and encodes start and goal poses on every query; doing that in
numpy avoids torch's per-call overhead and keeps torch out of the run-time path (docs/design.md
section 4). The arithmetic is that of model.vae.GeoVAE: tanh MLPs, m = u / |u|, and the RBF
uncertainty 1/sigma^2 = W phi(z) + eps, kappa = W' phi(z) + eps' with the two-scale features
phi_k = exp(-|z - c_k|^2 / h^2) + f exp(-|z - c_k|^2 / H^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from model.vae import GeoVAE


def _layers(mlp: torch.nn.Sequential) -> list[tuple[np.ndarray, np.ndarray]]:
    return [
        (m.weight.detach().double().numpy().T.copy(), m.bias.detach().double().numpy().copy())
        for m in mlp
        if isinstance(m, torch.nn.Linear)
    ]


def _mlp(layers: list[tuple[np.ndarray, np.ndarray]], h: np.ndarray) -> np.ndarray:
    """tanh MLP; one new array per layer (the rest in place: large temporaries cost page
    faults)."""
    for i, (w, b) in enumerate(layers):
        h = h @ w
        h += b
        if i < len(layers) - 1:
            np.tanh(h, out=h)
    return h


@dataclass(frozen=True)
class Decoded:
    """Decoder outputs for B latent points: mu, sigma (B, P) in metres, m (B, Q) unit, s (B,)
    the orientation dispersion kappa^-1/2."""

    mu: np.ndarray
    sigma: np.ndarray
    m: np.ndarray
    s: np.ndarray

    def take(self, rows) -> Decoded:
        """The outputs at `rows` (an index array or slice)."""
        return Decoded(self.mu[rows], self.sigma[rows], self.m[rows], self.s[rows])

    @staticmethod
    def stack(parts: list[Decoded]) -> Decoded:
        """The outputs of several batches, one after the other."""
        return Decoded(*(np.concatenate([getattr(p, f) for p in parts])
                         for f in ("mu", "sigma", "m", "s")))  # fmt: skip


class NumpyVAE:
    """Encoder mean and decoder of a GeoVAE, in float64 numpy."""

    def __init__(self, model: GeoVAE) -> None:
        if not model.rbf_fitted:
            raise ValueError("NumpyVAE: the model has no RBF networks (train it first)")
        self.position_dim, self.orientation_dim = model.position_dim, model.orientation_dim
        self.latent_dim = model.latent_dim
        self.encoder = _layers(model.encoder)
        self.decoder = _layers(model.decoder)
        as_np = lambda t: t.detach().double().numpy().copy()  # noqa: E731
        self.pos_mean, self.pos_scale = as_np(model.pos_mean), as_np(model.pos_scale)
        self.orientation_ref = as_np(model.orientation_ref)
        self.cluster_offset = model.cluster_offset
        self.centres = as_np(model.rbf_centres)
        self.bandwidth = float(model.rbf_bandwidth)
        self.wide_bandwidth = float(model.rbf_wide_bandwidth)
        self.wide_weight = float(model.rbf_wide_weight)
        # W = scale softplus(raw) (model.vae.GeoVAE.rbf_weights), in float64 from the parameters
        self.precision_w = float(model.precision_scale) * np.logaddexp(
            0.0, as_np(model.precision_raw)
        )
        self.kappa_w = float(model.kappa_scale) * np.logaddexp(0.0, as_np(model.kappa_raw))
        self.eps_precision, self.eps_kappa = model.eps_precision, model.eps_kappa
        # 16 for toy_jc (one exp per feature: 6.2 ms instead of 8.0 ms of decoding a replan on
        # an earlier pour model with the same ratio); 36 for grasp and pour: the two-exp path
        ratio = (self.wide_bandwidth / self.bandwidth) ** 2
        k = round(float(np.log2(ratio))) if ratio >= 1 else -1
        self._squarings = k if k >= 0 and abs(ratio - 2.0**k) < 1e-9 * ratio else -1
        # -|z - c|^2 / H^2 = [z, 1, |z|^2] @ [2 c / H^2; -|c|^2 / H^2; -1 / H^2]: (d + 2, K)
        H2 = self.wide_bandwidth**2
        self._centres_t = np.vstack([2.0 * self.centres.T, -(self.centres**2).sum(1), -np.ones(
            len(self.centres))]) / H2  # fmt: skip
        self._rbf_w = np.vstack([self.precision_w, self.kappa_w[None]]).T.copy()  # (K, P + 1)

    def encode(self, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Encoder mean mu_z (B, d) of positions x (B, P) in metres and unit q (B, Q)."""
        x, q = np.atleast_2d(x).astype(float), np.atleast_2d(q).astype(float)
        s = np.where((q @ self.orientation_ref) >= 0, 1.0, -1.0)[:, None]
        h = _mlp(self.encoder, np.concatenate([(x - self.pos_mean) / self.pos_scale, s * q], 1))
        f = h[:, : self.latent_dim]
        first = self.cluster_offset + np.logaddexp(0.0, f[:, :1])  # softplus
        return s * np.concatenate([first, f[:, 1:]], axis=1)

    def _uncertainty(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(1/sqrt(W phi + eps) (B, P) normalised, W' phi + eps' (B,)) at latent points z (B, d).
        Only the wide kernel's exp is taken when H^2 / h^2 = 2^k (the narrow one is the wide one
        squared k times), and the narrow one is clamped at 1e-304 first: subnormal numbers make
        the arithmetic several times slower and add nothing next to the wide term. The (B, K)
        values are worked on in place, one array instead of seven (large temporaries cost page
        faults: 200 points on the pour model decode in 0.65 ms instead of 1.7 ms); the scaled
        squared distances come from one product, at worst a rounding error below 0 (harmless)."""
        H2 = self.wide_bandwidth**2
        za = np.empty((len(z), z.shape[1] + 2))  # [z, 1, |z|^2]
        za[:, :-2], za[:, -2], za[:, -1] = z, 1.0, (z**2).sum(1)
        e = za @ self._centres_t  # -|z - c_k|^2 / H^2
        if self._squarings >= 0:
            np.exp(e, out=e)
            wide = e @ self._rbf_w
            phi = np.maximum(e, 1e-304 ** (0.5**self._squarings), out=e)
            for _ in range(self._squarings):
                phi *= phi
        else:
            wide = np.exp(e) @ self._rbf_w
            e *= H2 / self.bandwidth**2
            phi = np.exp(np.maximum(e, -700.0, out=e), out=e)
        out = phi @ self._rbf_w
        out += self.wide_weight * wide
        P = self.position_dim
        return 1.0 / np.sqrt(out[:, :P] + self.eps_precision), out[:, P] + self.eps_kappa

    def decode_position(self, z: np.ndarray) -> np.ndarray:
        """Position mean mu (B, P) in metres only (no uncertainty): the cheap part."""
        z = np.atleast_2d(z).astype(float)
        return _mlp(self.decoder, z)[:, : self.position_dim] * self.pos_scale + self.pos_mean

    def decode(self, z: np.ndarray) -> Decoded:
        """Decoder outputs at latent points z (B, d)."""
        z = np.atleast_2d(z).astype(float)
        out = _mlp(self.decoder, z)
        P = self.position_dim
        u = out[:, P:]
        sigma_n, kappa = self._uncertainty(z)
        return Decoded(
            mu=out[:, :P] * self.pos_scale + self.pos_mean,
            sigma=sigma_n * self.pos_scale,
            m=u / np.linalg.norm(u, axis=1, keepdims=True),
            s=1.0 / np.sqrt(kappa),
        )
