"""The off-manifold limits are multiples of the skill's training errors, scale with the data,
keep a floor for a model that reconstructs its data almost exactly, and a checkpoint without the
training errors is refused by name."""

from __future__ import annotations

import numpy as np
import pytest

from model.checkpoint import load_checkpoint
from model.dataset import load_dataset
from model.manifold_tolerance import FAR_OFF, FLOOR_DEG, FLOOR_SPREAD, WARN, ManifoldTolerance
from tests.planner.conftest import PRETRAINED


def test_the_limits_scale_with_the_training_errors_and_the_data():
    t = ManifoldTolerance(position_p95=0.01, degrees_p95=3.0, spread=0.1)
    assert (t.warn.position, t.warn.degrees) == pytest.approx((WARN * 0.01, WARN * 3.0))
    assert (t.far_off.position, t.far_off.degrees) == pytest.approx((FAR_OFF * 0.01, FAR_OFF * 3))
    big = ManifoldTolerance(position_p95=10.0, degrees_p95=3.0, spread=100.0)  # 1000x the size
    assert big.far_off.position == pytest.approx(1000 * t.far_off.position)
    exact = ManifoldTolerance(position_p95=0.0, degrees_p95=0.0, spread=0.1)
    assert exact.warn.position == pytest.approx(WARN * FLOOR_SPREAD * 0.1)
    assert exact.warn.degrees == pytest.approx(WARN * FLOOR_DEG)
    assert t.warn.exceeded(0.03, 0.0) and t.warn.exceeded(0.0, 7.0)
    assert not t.warn.exceeded(0.019, 5.9)


def test_the_shipped_skills_carry_their_training_errors():
    for skill in ("grasp", "pour", "toy_jc"):
        model, _, report = load_checkpoint(PRETRAINED / f"{skill}.pt")
        t = ManifoldTolerance.of(report, model)
        assert t.position_p95 == report["pos_err_p95_m"] > 0
        extent = np.ptp(load_dataset(PRETRAINED / f"{skill}.npz").position, axis=0).max()
        assert 0 < t.far_off.position < 0.5 * extent  # well within the data's own extent
        del report["ori_err_p95_deg"]
        with pytest.raises(ValueError, match=r"report\.ori_err_p95_deg: missing"):
            ManifoldTolerance.of(report, model)
