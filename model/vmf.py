"""Von Mises-Fisher densities on S^{D-1} in log space (paper Sec. III, docs/design.md section 3).

vMF(q | m, k) = C_D(k) exp(k m.q),
log C_D(k) = (D/2 - 1) log k - (D/2) log(2 pi) - log I_{D/2-1}(k).
The orientation likelihood is the antipodal mixture 1/2 vMF(q | m, k) + 1/2 vMF(q | -m, k), so
q and -q have the same density. Everything is computed from exponentially scaled Bessel functions
or closed forms, so it neither overflows for large k nor loses precision for small k.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

SUPPORTED_DIMS = (2, 3, 4)
_LOG_2PI = math.log(2.0 * math.pi)
_LOG_2 = math.log(2.0)


def log_bessel_iv(nu: float, kappa: Tensor) -> Tensor:
    """log I_nu(k) for nu in {0, 1/2, 1}, stable for k in (0, 1e4] and beyond.

    nu = 0, 1: log(i0e/i1e(k)) + k. nu = 1/2: I_{1/2}(k) = sqrt(2 / (pi k)) sinh(k) with
    log sinh(k) = k + log(-expm1(-2k)) - log 2 (exact for small k, no overflow for large k).
    """
    if nu == 0:
        return torch.log(torch.special.i0e(kappa)) + kappa
    if nu == 1:
        return torch.log(torch.special.i1e(kappa)) + kappa
    if nu == 0.5:
        log_sinh = kappa + torch.log(-torch.expm1(-2.0 * kappa)) - _LOG_2
        return 0.5 * (_LOG_2 - math.log(math.pi) - torch.log(kappa)) + log_sinh
    raise ValueError(f"log_bessel_iv: order {nu} not supported (only 0, 1/2, 1)")


def log_normaliser(kappa: Tensor, D: int) -> Tensor:
    """log C_D(k) of the vMF on S^{D-1} (docs/design.md section 3), for D in {2, 3, 4}.

    D=4: log C_4 = log k - 2 log(2 pi) - log I_1(k), i.e. C_4 = k / (4 pi^2 I_1(k)).
    D=3: log C_3 = log k - log(4 pi) - log sinh k (I_{1/2} in closed form).
    D=2: log C_2 = -log(2 pi) - log I_0(k).
    """
    if D not in SUPPORTED_DIMS:
        raise ValueError(f"log_normaliser: D={D} not supported (only {SUPPORTED_DIMS})")
    kappa = torch.as_tensor(kappa)
    if D == 3:  # closed form avoids log k / log I_{1/2} cancellation for small k
        log_sinh = kappa + torch.log(-torch.expm1(-2.0 * kappa)) - _LOG_2
        return torch.log(kappa) - math.log(4.0 * math.pi) - log_sinh
    nu = D / 2.0 - 1.0
    log_k = torch.log(kappa) if nu != 0 else torch.zeros_like(kappa)
    return nu * log_k - (D / 2.0) * _LOG_2PI - log_bessel_iv(nu, kappa)


def log_density(q: Tensor, m: Tensor, kappa: Tensor) -> Tensor:
    """log vMF(q | m, k) = log C_D(k) + k m.q; q, m (..., D) unit vectors, kappa (...)."""
    D = q.shape[-1]
    return log_normaliser(kappa, D) + kappa * (m * q).sum(-1)


def antipodal_log_density(q: Tensor, m: Tensor, kappa: Tensor) -> Tensor:
    """log(1/2 vMF(q | m, k) + 1/2 vMF(q | -m, k)) (docs/design.md section 3).

    = log C(k) + k|m.q| + log((1 + exp(-2k|m.q|)) / 2), computed as
    log C(k) + logaddexp(k m.q, -k m.q) - log 2: never exp then log. Even in q by construction.
    """
    D = q.shape[-1]
    t = kappa * (m * q).sum(-1)
    return log_normaliser(kappa, D) + torch.logaddexp(t, -t) - _LOG_2
