"""Checks of a trained model's latent space, shared by the toy training tests and the tests of
the shipped skills: uncertainty off the data, and the two antipodal clusters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from scipy.spatial import cKDTree

from model.dataset import DemoDataset
from model.metric import magnification_factor
from model.orientation_sign import consistent_signs
from model.skill_config import SkillConfig
from model.training import doubled_data, reconstruction_errors
from model.vae import GeoVAE


@dataclass(frozen=True)
class Trained:
    dataset: DemoDataset
    skill: SkillConfig
    model: GeoVAE
    report: dict[str, Any]
    position: np.ndarray  # doubled rows
    orientation: np.ndarray
    sign: np.ndarray  # +1 for the recorded q, -1 for its copy -q
    codes: np.ndarray  # encoder means of the doubled rows

    def grid(self, n: int = 60, margin: float = 0.25) -> np.ndarray:
        """n x n latent grid over the codes' bounding box grown by `margin` of its extent."""
        lo, hi = self.codes.min(0), self.codes.max(0)
        pad = margin * (hi - lo)
        axes = [np.linspace(lo[i] - pad[i], hi[i] + pad[i], n) for i in range(2)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 2)


def trained(ds: DemoDataset, skill: SkillConfig, model: GeoVAE, report: dict) -> Trained:
    """Bundle a model with its doubled training rows and their codes (encoder means)."""
    pos, ori, sign = doubled_data(ds)
    dtype = model.pos_mean.dtype
    with torch.no_grad():
        mu, _ = model.encode(torch.as_tensor(pos, dtype=dtype), torch.as_tensor(ori, dtype=dtype))
    return Trained(ds, skill, model, report, pos, ori, sign, mu.numpy())


def check_uncertainty_off_the_data(t: Trained, label: str) -> None:
    """On every grid point >= 3 RBF bandwidths from every code: sigma and 1/kappa >= 10x their
    median on the data, and the magnification factor higher than on the data where sigma has not
    saturated.

    Far enough out (about 6 bandwidths with eps_precision 1e-12) the precision W phi(z) falls to
    its floor: sigma stops at eps_precision^-1/2, its Jacobian vanishes and so does the metric.
    That far field is walled in: every straight line from the data out to it crosses points
    whose magnification factor is above the data's 95th percentile, which is checked too.
    """
    h = float(t.model.rbf_bandwidth)
    grid = t.grid(n=60, margin=0.25)
    dist, nearest = cKDTree(t.codes).query(grid)
    far_mask = dist >= 3 * h
    far, anchor = grid[far_mask], t.codes[nearest[far_mask]]
    assert len(far) > 200, f"only {len(far)} grid points are 3 bandwidths from the data"
    dtype = t.model.pos_mean.dtype
    zf = torch.as_tensor(far, dtype=dtype)
    zd = torch.as_tensor(t.codes, dtype=dtype)
    with torch.no_grad():
        _, sig_f, _, kap_f = t.model.decode(zf)
        _, sig_d, _, kap_d = t.model.decode(zd)
    sig_f, sig_d = sig_f.mean(-1).numpy(), sig_d.mean(-1).numpy()
    disp_f, disp_d = (1 / kap_f).numpy(), (1 / kap_d).numpy()
    mf_f = magnification_factor(t.model, zf).detach().numpy()
    mf_d = magnification_factor(t.model, zd).detach().numpy()
    ceiling = t.model.eps_precision**-0.5 * float(t.model.pos_scale[0])
    saturated = sig_f > 0.5 * ceiling
    walled = _walled(t, anchor[saturated], far[saturated], np.percentile(mf_d, 95))
    print(
        f"\n{label}: {len(far)} grid points >= 3 bandwidths (h={h:.3f}) from every code: "
        f"sigma min {sig_f.min():.3g} vs median {np.median(sig_d):.3g} on data "
        f"({sig_f.min() / np.median(sig_d):.0f}x); 1/kappa min {disp_f.min():.3g} vs "
        f"{np.median(disp_d):.3g} ({disp_f.min() / np.median(disp_d):.0f}x); magnification "
        f"median {np.median(mf_f):.2f} (unsaturated {np.median(mf_f[~saturated]):.2f}) vs data "
        f"median {np.median(mf_d):.2f} p95 "
        f"{np.percentile(mf_d, 95):.2f}; {np.mean(mf_f[~saturated] > np.median(mf_d)):.1%} of "
        f"the {np.sum(~saturated)} unsaturated far points above the data median; "
        f"{np.sum(saturated)} saturated far points, {walled:.1%} of them walled in"
    )
    assert sig_f.min() >= 10 * np.median(sig_d)
    assert disp_f.min() >= 10 * np.median(disp_d)
    # where sigma has not saturated the metric is higher than on the data; where it has (the
    # metric vanishes there) the far field is walled in
    assert np.median(mf_f[~saturated]) > np.percentile(mf_d, 95)
    assert np.mean(mf_f[~saturated] > np.median(mf_d)) > 0.99
    assert walled == 1.0


def _walled(t: Trained, start: np.ndarray, end: np.ndarray, level: float) -> float:
    """Share of the straight segments start -> end (up to 300 of them) on which the
    magnification factor exceeds `level` somewhere (40 samples per segment)."""
    if len(start) == 0:
        return 1.0
    pick = np.linspace(0, len(start) - 1, min(len(start), 300)).round().astype(int)
    s = np.linspace(0.0, 1.0, 40)[None, :, None]
    pts = start[pick, None] + s * (end[pick, None] - start[pick, None])
    z = torch.as_tensor(pts.reshape(-1, pts.shape[-1]), dtype=t.model.pos_mean.dtype)
    mf = magnification_factor(t.model, z).detach().numpy().reshape(len(pick), -1)
    return float(np.mean(mf.max(axis=1) > level))


def check_antipodal_clusters(t: Trained, label: str, max_pos_m: float, max_ori_deg: float) -> None:
    """q and -q of each pose encode far apart, into two clusters, one per hemisphere (see
    model.orientation_sign), and both decode back (median errors of each half within the bounds)."""
    n = len(t.dataset.position)
    h_sign = consistent_signs(t.dataset)
    label_sign = np.concatenate([h_sign, -h_sign])  # of the doubled rows
    zp, zm = t.codes[:n], t.codes[n:]  # the same poses with q and with -q
    h = float(t.model.rbf_bandwidth)
    pair = np.linalg.norm(zp - zm, axis=1)
    _, nn = cKDTree(t.codes).query(t.codes, k=6)
    purity = np.mean(label_sign[nn[:, 1:]] == label_sign[:, None])
    plus, minus = t.codes[label_sign > 0], t.codes[label_sign < 0]
    gap = cKDTree(plus).query(minus)[0]  # each code of one cluster to the nearest of the other
    pos_err, ori_err = reconstruction_errors(t.model, t.position, t.orientation)
    print(
        f"\n{label}: pair distance median {np.median(pair) / h:.1f} h (min {pair.min() / h:.2f} "
        f"h); 6-NN cluster purity {purity:.4f}; code to the nearest of the other cluster median "
        f"{np.median(gap) / h:.1f} h, min {gap.min() / h:.2f} h; {np.mean(pair < h):.2%} of poses "
        f"within h of their mirror; median errors +q {1e3 * np.median(pos_err[:n]):.2f} mm "
        f"{np.median(ori_err[:n]):.2f} deg, -q {1e3 * np.median(pos_err[n:]):.2f} mm "
        f"{np.median(ori_err[n:]):.2f} deg"
    )
    assert np.median(pair) > 3 * h
    assert np.mean(pair > h) > 0.95
    assert purity > 0.99
    # each demo lies wholly in one half-plane: the encoder's hemisphere holds the data
    assert np.mean(np.sign(t.codes[:, 0]) == label_sign) > 0.999
    assert np.median(gap) > h
    for part in (slice(0, n), slice(n, 2 * n)):
        assert np.median(ori_err[part]) <= max_ori_deg
        assert np.median(pos_err[part]) <= max_pos_m
