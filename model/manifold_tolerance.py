"""How far off its learned manifold a pose may lie, in the skill's own terms.

A pose is judged by its reconstruction error (encoder mean, then decoder). What counts as large
depends on the skill: on its data's size and units and on how well the model learned it. So the
limits are multiples of the training data's own reconstruction error (the 95th percentile over
its rows, which training writes into the checkpoint's report), never a fixed length: a model of
demonstrations 11 x 17 units across is judged as the same model of the data in metres. A floor
proportional to the data's spread (its RMS position spread, the model's `pos_scale`) keeps a
model that reconstructs its data almost exactly from refusing every pose off it.

- `warn`: the planner notes the pose as off the manifold (its geodesic starts from the nearest
  learned pose); the campaign draws its off-demo starts within it.
- `far_off`: geodesic and run-controller refuse the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

WARN = 2.0  # x the training p95: a warning beyond it
FAR_OFF = 8.0  # x the training p95: refused beyond it
FLOOR_SPREAD = 0.02  # the position p95 counts as at least this x the data's RMS spread
FLOOR_DEG = 1.0  # and the orientation p95 as at least this (degrees carry no unit)
REPORT_KEYS = ("pos_err_p95_m", "ori_err_p95_deg")


@dataclass(frozen=True)
class Limits:
    """A position error (the data's units, metres for a robot) and an orientation error (deg)."""

    position: float
    degrees: float

    def exceeded(self, position: float, degrees: float) -> bool:
        return position > self.position or degrees > self.degrees

    def describe(self) -> str:
        return f"{format_length(self.position)} and {self.degrees:.0f} deg"


@dataclass(frozen=True)
class ManifoldTolerance:
    """The training reconstruction errors of a skill and the spread of its positions."""

    position_p95: float
    degrees_p95: float
    spread: float

    def limits(self, factor: float) -> Limits:
        """`factor` x the training p95, each p95 floored (module docstring)."""
        return Limits(factor * max(self.position_p95, FLOOR_SPREAD * self.spread),
                      factor * max(self.degrees_p95, FLOOR_DEG))  # fmt: skip

    @property
    def warn(self) -> Limits:
        return self.limits(WARN)

    @property
    def far_off(self) -> Limits:
        return self.limits(FAR_OFF)

    @classmethod
    def of(cls, report: dict[str, Any], model) -> ManifoldTolerance:
        """From a checkpoint's report and its GeoVAE (ValueError naming a missing report key)."""
        missing = [k for k in REPORT_KEYS if k not in report]
        if missing:
            raise ValueError(f"report.{missing[0]}: missing (a checkpoint from an older "
                             "geoskill train; train it again)")  # fmt: skip
        bad = [k for k in REPORT_KEYS if isinstance(report[k], bool)
               or not isinstance(report[k], (int, float)) or not 0 <= report[k] < math.inf]
        if bad:
            raise ValueError(f"report.{bad[0]}: {report[bad[0]]!r} is not a non-negative number")
        spread = float(np.mean(model.pos_scale.detach().numpy()))
        return cls(float(report["pos_err_p95_m"]), float(report["ori_err_p95_deg"]), spread)


def pose_errors(vae, poses: np.ndarray, codes: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(position errors, orientation errors in degrees) of the reconstructions of `poses`
    (B, P + Q) through `vae` (a planner.numpy_vae.NumpyVAE): decoded from `codes` (B, d) if
    given, else from the encoder means."""
    P = vae.position_dim
    x, q = poses[:, :P], poses[:, P:]
    d = vae.decode(vae.encode(x, q) if codes is None else codes)
    err = np.linalg.norm(d.mu - x, axis=1)
    c = np.minimum(1.0, np.abs(np.sum(d.m * q, axis=1)))
    return err, np.degrees((2.0 if q.shape[1] == 4 else 1.0) * np.arccos(c))


def format_length(value: float) -> str:
    """A length for a message: in mm below a metre, else in the data's units (m)."""
    return f"{1e3 * value:.0f} mm" if value < 1.0 else f"{value:.3g} m"
