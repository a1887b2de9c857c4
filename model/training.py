"""Two-phase training of the VAE (paper Sec. III, docs/design.md section 3).

The data are doubled: every row once with q and once with -q.

Phase 1 (means): maximise
    ELBO = alpha E_q[log p(x|z)] + beta E_q[log p(q|z)] - KL(q(z|x,q) || N(0, I))
over the encoder and the decoder, with the position sigma and the vMF kappa FIXED to the global
values training.phase1_sigma (normalised units) and training.phase1_kappa. A fixed, small noise
level keeps the reconstruction terms strong against the KL from the first step; a learned global
variance starts large and lets the posterior collapse onto one latent axis (measured on toy_jc:
position error stuck near 25 mm).
Phase 2 (uncertainty): freeze the encoder and decoder, run k-means (scipy kmeans2, seeded) on the
encoder means of the doubled data, set the RBF bandwidth from the centres' spread, and fit the RBF
weights of the position precision and the vMF concentration by maximising the same expected
log-likelihood (z sampled from the frozen encoder). The RBF weights start where the precision and
kappa equal their global maximum-likelihood values over the training data, so the optimiser only
has to shape them.

Off the data sigma grows until W phi(z) falls to eps_precision, then saturates and its Jacobian
(hence the metric) vanishes. Two kernels on the same centres handle the two scales (vae.py): a
narrow one (h = rbf_bandwidth_scale of the centres' spread / 4) makes valleys as narrow as the
data, and a wide one (H = rbf_wide_scale of it, weight 1e-5) keeps sigma growing, and the metric
large, out to ~6 H; eps_precision 1e-12 sets where it finally saturates. Measured: with the wide
kernel alone (h = H) geodesics on toy_jc kept no closer to the data than the straight latent
line (mean distance ratio 0.93) and grasp's differed from the demos by 42 mm (DTW mean); with
the narrow kernel alone most of the latent box saturated; with both (scales 0.25 and 1.0),
0.09 and 14 mm. grasp uses 0.1 and 0.6 (configs/skills/grasp.yaml): with 0.25 and 1.0 the walls
between neighbouring demonstrations were too low and its geodesics differed from 3 of the 8
demos by more than 15 mm (DTW), with 0.1 and 0.6 from none (largest 12.1 mm). pour uses 0.1
and 0.6 too: with 0.25 and 1.0 the geodesics of its group 0 rose straight from the start to the
carry 20 cm above it (DTW 110-125 mm), with 0.1 and 0.6 the largest was 16.6 mm (0.15: 3 of 15
over 15 mm; 0.075: group 0 cut across again); the shipped model, trained with seed 1, 12.1 mm.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import torch
from scipy.cluster.vq import kmeans2
from scipy.optimize import minimize_scalar
from tqdm.auto import tqdm

from model.dataset import DemoDataset
from model.orientation_sign import reference_orientation
from model.skill_config import SkillConfig
from model.vae import GeoVAE
from model.vmf import log_normaliser

PHASE2_FEATURE_LIMIT = 100_000_000  # rows x centres of phase 2's cached features (400 MB float32)


def doubled_data(ds: DemoDataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position, orientation, sign): every row with q (sign +1) and then with -q (sign -1)."""
    n = len(ds.position)
    pos = np.concatenate([ds.position, ds.position])
    ori = np.concatenate([ds.orientation, -ds.orientation])
    sign = np.concatenate([np.ones(n), -np.ones(n)])
    return pos, ori, sign


def orientation_error_deg(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Angle between orientations, q and -q counted as one.

    Q=4 (unit quaternions): the rotation angle 2 acos|q1.q2|. Other Q (directions on S^{Q-1},
    e.g. the toy S^2): the angle between the axes, acos|q1.q2|.
    """
    q1 = q1 / np.linalg.norm(q1, axis=-1, keepdims=True)
    q2 = q2 / np.linalg.norm(q2, axis=-1, keepdims=True)
    c = np.clip(np.abs((q1 * q2).sum(-1)), 0.0, 1.0)
    factor = 2.0 if q1.shape[-1] == 4 else 1.0
    return np.degrees(factor * np.arccos(c))


@torch.no_grad()
def reconstruction_errors(
    model: GeoVAE, position: np.ndarray, orientation: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Position error (original units) and orientation error (deg) through encoder mean ->
    decoder mean, per row."""
    dtype = model.pos_mean.dtype
    x = torch.as_tensor(position, dtype=dtype)
    q = torch.as_tensor(orientation, dtype=dtype)
    mu_z, _ = model.encode(x, q)
    mu_x, _, m, _ = model.decode(mu_z)
    pos_err = torch.linalg.vector_norm(mu_x - x, dim=-1).numpy()
    return pos_err, orientation_error_deg(m.numpy(), orientation)


def rbf_bandwidth(centres: np.ndarray, scale: float) -> float:
    """h = scale * s / 4, s = RMS over latent axes of the centres' standard deviation (used for
    both the narrow and the wide kernel, with their own scales).

    Tied to how far the encoded data spread, not to the spacing of neighbouring centres: the
    wide kernel's tails then reach across the latent box around the data.
    """
    s = float(np.sqrt(np.mean(np.var(centres, axis=0)))) if len(centres) > 1 else 0.0
    return scale * (s / 4.0 if s > 0 else 1.0)


def ml_kappa(abs_dot: torch.Tensor, D: int) -> float:
    """Maximum-likelihood concentration of the antipodal vMF mixture given |m.q| per row."""

    def nll(log_k: float) -> float:
        k = torch.tensor(math.exp(log_k), dtype=torch.float64)
        t = k * abs_dot
        return -float((log_normaliser(k, D) + torch.logaddexp(t, -t)).mean())

    res = minimize_scalar(nll, bounds=(math.log(1e-2), math.log(1e6)), method="bounded")
    return float(math.exp(res.x))


def _elbo_terms(
    model: GeoVAE, x_n: torch.Tensor, q: torch.Tensor, x: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per-row (log p(x|z), log p(q|z), KL) with one reparametrised sample z ~ q(z|x,q)."""
    mu_z, logvar = model.encode(x, q)
    z = mu_z + torch.exp(0.5 * logvar) * torch.randn_like(mu_z)
    mu_n, sigma_n, m, kappa = model.decode_normalised(z)
    kl = 0.5 * (mu_z**2 + torch.exp(logvar) - 1.0 - logvar).sum(-1)
    return model.log_px(x_n, mu_n, sigma_n), model.log_pq(q, m, kappa), kl


def _batches(n: int, batch_size: int, gen: torch.Generator) -> list[torch.Tensor]:
    return list(torch.randperm(n, generator=gen).split(batch_size))


def _cosine_lr(opt: torch.optim.Optimizer, lr0: float, epoch: int, epochs: int) -> None:
    """Cosine decay from lr0 to lr0 / 20 over the phase (fine convergence of the means)."""
    lr = lr0 * (0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * epoch / max(epochs, 1))))
    for group in opt.param_groups:
        group["lr"] = lr


def _phase1(model, x, x_n, q, tcfg, epochs, gen, progress) -> tuple[tuple[float, ...], list[float]]:
    """Train encoder + decoder by the ELBO with fixed global sigma, kappa.

    Returns the final epoch's (log p(x|z), log p(q|z), KL) and each epoch's duration (s)."""
    opt = torch.optim.Adam(model.means_parameters(), lr=tcfg.learning_rate)
    model.train()
    n = len(x)
    terms = (0.0, 0.0, 0.0)
    durations: list[float] = []
    bar = tqdm(range(epochs), desc="phase 1 (means)", disable=not progress, leave=False)
    for epoch in bar:
        start = time.perf_counter()
        _cosine_lr(opt, tcfg.learning_rate, epoch, epochs)
        sums = np.zeros(3)
        for idx in _batches(n, tcfg.batch_size, gen):
            lpx, lpq, kl = _elbo_terms(model, x_n[idx], q[idx], x[idx])
            loss = -(tcfg.alpha * lpx + tcfg.beta * lpq - kl).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sums += [float(lpx.detach().sum()), float(lpq.detach().sum()), float(kl.detach().sum())]
        terms = (sums[0] / n, sums[1] / n, sums[2] / n)
        durations.append(time.perf_counter() - start)
        bar.set_postfix(log_px=f"{terms[0]:.2f}", log_pq=f"{terms[1]:.2f}", kl=f"{terms[2]:.2f}")
    bar.close()
    for p in model.means_parameters():
        p.requires_grad_(False)
    return terms, durations


def _phase2(
    model, x, x_n, q, mcfg, tcfg, epochs, gen, rng, progress
) -> tuple[tuple[float, ...], list[float]]:
    """k-means on the encoder means, bandwidth, then fit the RBF weights by max likelihood.

    The means are frozen, so z ~ q(z|x,q) (tcfg.rbf_samples draws per row) and the decoded
    means at those z are computed once; each step only evaluates the RBF networks.
    """
    n, Q = len(x), q.shape[-1]
    with torch.no_grad():
        mu_z, logvar = model.encode(x, q)
        mu_n0, _, m0, _ = model.decode_normalised(mu_z)
        sigma0 = float(torch.sqrt(((x_n - mu_n0) ** 2).mean()))
        kappa0 = ml_kappa((m0 * q).sum(-1).abs().double(), Q)
        S = tcfg.rbf_samples
        eps = torch.randn((S, *mu_z.shape), generator=gen)
        z_s = (mu_z + torch.exp(0.5 * logvar) * eps).reshape(S * n, -1)
        mu_s, _, m_s, _ = model.decode_normalised(z_s)
        x_s, q_s = x_n.repeat(S, 1), q.repeat(S, 1)
    K = min(mcfg.rbf_centres, n)
    centres, _ = kmeans2(mu_z.double().numpy(), K, iter=20, minit="++", seed=rng)
    h = rbf_bandwidth(centres, mcfg.rbf_bandwidth_scale)
    wide = (rbf_bandwidth(centres, mcfg.rbf_wide_scale), mcfg.rbf_wide_weight)
    c = torch.as_tensor(centres, dtype=torch.float32)
    model.set_rbf(c, h, 1.0, 1.0, *wide)
    with torch.no_grad():
        phi_sum = float(model.rbf_features(mu_z).sum(-1).mean())
    # start where precision and kappa equal their global maximum-likelihood values on the data
    model.set_rbf(c, h, 1.0 / (sigma0**2 * phi_sum), kappa0 / phi_sum, *wide)
    # z_s, the centres and h stay fixed in this phase: compute the features once if they fit
    with torch.no_grad():
        phi_s = model.rbf_features(z_s) if len(z_s) * K <= PHASE2_FEATURE_LIMIT else None
    opt = torch.optim.Adam(model.rbf_parameters(), lr=tcfg.rbf_learning_rate)
    terms = (0.0, 0.0)
    durations: list[float] = []
    bar = tqdm(range(epochs), desc="phase 2 (RBF)", disable=not progress, leave=False)
    for _ in bar:
        start = time.perf_counter()
        sums = np.zeros(2)
        for idx in _batches(S * n, tcfg.batch_size, gen):
            phi = phi_s[idx] if phi_s is not None else model.rbf_features(z_s[idx])
            sigma_n, kappa = model.uncertainty_from_features(phi)
            lpx = model.log_px(x_s[idx], mu_s[idx], sigma_n)
            lpq = model.log_pq(q_s[idx], m_s[idx], kappa)
            loss = -(tcfg.alpha * lpx + tcfg.beta * lpq).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sums += [float(lpx.detach().sum()), float(lpq.detach().sum())]
        terms = (sums[0] / (S * n), sums[1] / (S * n))
        durations.append(time.perf_counter() - start)
        bar.set_postfix(log_px=f"{terms[0]:.2f}", log_pq=f"{terms[1]:.2f}")
    bar.close()
    for p in model.parameters():
        p.requires_grad_(False)
    return terms, durations


def train(
    dataset: DemoDataset,
    skill_cfg: SkillConfig,
    epochs: int | None = None,
    seed: int | None = None,
    progress: bool = True,
) -> tuple[GeoVAE, dict[str, Any]]:
    """Train the VAE on `dataset` with the model/training parts of `skill_cfg`.

    `epochs` overrides training.epochs (phase 1; phase 2 runs training.rbf_epochs, or fewer
    if `epochs` is smaller), `seed` overrides training.seed. Deterministic for a given seed
    (torch and numpy generators seeded; torch runs single-threaded while training, which is
    also the fastest for these small networks). Returns the model (eval mode, no gradients)
    and a report of plain floats, ints and strings.
    """
    mcfg, tcfg = skill_cfg.model, skill_cfg.training
    P, Q = dataset.position.shape[1], dataset.orientation.shape[1]
    if (skill_cfg.position_dim, skill_cfg.orientation_dim) != (P, Q):
        raise ValueError(
            f"dataset has P={P}, Q={Q} but skill {skill_cfg.name!r} expects "
            f"P={skill_cfg.position_dim}, Q={skill_cfg.orientation_dim}"
        )
    epochs1 = int(epochs if epochs is not None else tcfg.epochs)
    epochs2 = int(min(tcfg.rbf_epochs, epochs1) if epochs is not None else tcfg.rbf_epochs)
    seed = int(seed if seed is not None else tcfg.seed)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        gen = torch.Generator().manual_seed(seed)
        t0 = time.perf_counter()
        model = GeoVAE(
            P, Q, mcfg.latent_dim, mcfg.hidden, mcfg.eps_precision, mcfg.eps_kappa,
            cluster_offset=mcfg.cluster_offset,
        )  # fmt: skip
        q_ref = reference_orientation(dataset)
        model.orientation_ref.copy_(torch.as_tensor(q_ref, dtype=torch.float32))
        pos, ori, _ = doubled_data(dataset)
        scale = float(np.sqrt(np.mean(pos.var(0)))) or 1.0
        model.pos_mean.copy_(torch.as_tensor(pos.mean(0), dtype=torch.float32))
        model.pos_scale.fill_(scale)
        model.log_sigma0.fill_(math.log(tcfg.phase1_sigma))
        model.log_kappa0.fill_(math.log(tcfg.phase1_kappa))
        x = torch.as_tensor(pos, dtype=torch.float32)
        q = torch.as_tensor(ori, dtype=torch.float32)
        x_n = model.normalise_position(x)
        phase1, epoch1_s = _phase1(model, x, x_n, q, tcfg, epochs1, gen, progress)
        t1 = time.perf_counter()
        phase2, epoch2_s = _phase2(model, x, x_n, q, mcfg, tcfg, epochs2, gen, rng, progress)
        model.eval()
        t2 = time.perf_counter()
        pos_err, ori_err = reconstruction_errors(model, pos, ori)
    finally:
        torch.set_num_threads(threads)

    sigma0 = float(torch.exp(model.log_sigma0)) * scale
    report: dict[str, Any] = {
        "skill": skill_cfg.name,
        "seed": seed,
        "epochs": epochs1,
        "rbf_epochs": epochs2,
        "n_rows": len(dataset.position),
        "n_rows_doubled": len(pos),
        "n_centres": int(model.n_centres),
        "orientation_ref_min_dot": float(np.abs(dataset.orientation @ q_ref).min()),
        "rbf_bandwidth": float(model.rbf_bandwidth),
        "train_time_s": float(t2 - t0),
        "phase1_time_s": float(t1 - t0),
        "phase2_time_s": float(t2 - t1),
        "phase1_epoch_s_p50": float(np.percentile(epoch1_s, 50)),
        "phase1_epoch_s_p95": float(np.percentile(epoch1_s, 95)),
        "phase2_epoch_s_p50": float(np.percentile(epoch2_s, 50)),
        "phase2_epoch_s_p95": float(np.percentile(epoch2_s, 95)),
        "phase1_log_px": float(phase1[0]),
        "phase1_log_pq": float(phase1[1]),
        "phase1_kl": float(phase1[2]),
        "phase1_elbo": float(tcfg.alpha * phase1[0] + tcfg.beta * phase1[1] - phase1[2]),
        "phase1_sigma_m": sigma0,
        "phase1_kappa": float(torch.exp(model.log_kappa0)),
        "phase2_log_px": float(phase2[0]),
        "phase2_log_pq": float(phase2[1]),
        "pos_err_median_m": float(np.median(pos_err)),
        "pos_err_p95_m": float(np.percentile(pos_err, 95)),
        "ori_err_median_deg": float(np.median(ori_err)),
        "ori_err_p95_deg": float(np.percentile(ori_err, 95)),
    }
    bad = [k for k, v in report.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise FloatingPointError(f"training of {skill_cfg.name!r} diverged: {bad[0]} is {report}")
    return model, report


def format_report(report: dict[str, Any]) -> str:
    """The one-line summary printed after training."""
    return (
        f"{report['skill']}: {report['train_time_s']:.1f} s, "
        f"position error median {1000 * report['pos_err_median_m']:.2f} mm "
        f"p95 {1000 * report['pos_err_p95_m']:.2f} mm, orientation error median "
        f"{report['ori_err_median_deg']:.2f} deg p95 {report['ori_err_p95_deg']:.2f} deg, "
        f"ELBO {report['phase1_elbo']:.2f} (log p(x|z) {report['phase1_log_px']:.2f}, "
        f"log p(q|z) {report['phase1_log_pq']:.2f}, KL {report['phase1_kl']:.2f}), "
        f"{report['n_centres']} RBF centres, h {report['rbf_bandwidth']:.3g}"
    )
