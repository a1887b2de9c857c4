"""The shipped skills (model/pretrained/<skill>.pt on <skill>.npz): reconstruction of the
training poses, uncertainty off the data, the antipodal clusters, and the figures they ship with."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from model.checkpoint import load_checkpoint
from model.dataset import load_dataset
from model.skill_config import load_skill
from model.training import reconstruction_errors
from tests.model.latent_checks import (
    Trained,
    check_antipodal_clusters,
    check_uncertainty_off_the_data,
    trained,
)

PRETRAINED = Path(__file__).resolve().parents[2] / "model" / "pretrained"
FIGURES = Path(__file__).resolve().parents[2] / "docs" / "figures"
ROBOT_SKILLS = ("grasp", "pour")
SKILLS = (*ROBOT_SKILLS, "toy_jc")
MAX_MEDIAN_POS_M = 0.005  # the goal for the median reconstruction error of grasp and pour
MAX_MEDIAN_ORI_DEG = 3.0


@pytest.fixture(scope="module", params=SKILLS)
def shipped(request) -> Trained:
    name = request.param
    model, skill, report = load_checkpoint(PRETRAINED / f"{name}.pt")
    assert skill == load_skill(name), f"{name}.pt was trained with another {name}.yaml"
    return trained(load_dataset(PRETRAINED / f"{name}.npz"), skill, model, report)


def test_shipped_files_are_small():
    for name in SKILLS:
        for ext in ("npz", "pt"):
            size = (PRETRAINED / f"{name}.{ext}").stat().st_size
            assert size < 5 * 2**20, f"{name}.{ext}: {size} bytes"
        assert (FIGURES / f"{name}_latent.png").stat().st_size > 10_000


def test_reconstruction_of_the_training_poses(shipped):
    t = shipped
    n = len(t.dataset.position)
    pos_err, ori_err = reconstruction_errors(t.model, t.dataset.position, t.dataset.orientation)
    unit = "mm" if t.skill.position_dim == 3 else "e-3"
    print(
        f"\n{t.skill.name}: {n} poses, position median {1e3 * np.median(pos_err):.2f} {unit} "
        f"p95 {1e3 * np.percentile(pos_err, 95):.2f} {unit}, orientation median "
        f"{np.median(ori_err):.2f} deg p95 {np.percentile(ori_err, 95):.2f} deg; "
        f"trained in {t.report['train_time_s']:.0f} s"
    )
    # the checkpoint's report was computed on the same rows (doubled: q and -q)
    assert t.report["pos_err_median_m"] == pytest.approx(
        np.median(reconstruction_errors(t.model, t.position, t.orientation)[0]), rel=1e-4
    )
    if t.skill.name in ROBOT_SKILLS:
        assert np.median(pos_err) <= MAX_MEDIAN_POS_M
        assert np.median(ori_err) <= MAX_MEDIAN_ORI_DEG
    else:  # the toy: positions span about 2 units, S^2 axes
        assert np.median(pos_err) <= 0.05 and np.median(ori_err) <= 6.0


def test_uncertainty_grows_off_the_data(shipped):
    check_uncertainty_off_the_data(shipped, f"{shipped.skill.name} (shipped)")


def test_q_and_minus_q_encode_to_two_clusters_that_both_decode(shipped):
    robot = shipped.skill.name in ROBOT_SKILLS
    check_antipodal_clusters(
        shipped,
        f"{shipped.skill.name} (shipped)",
        MAX_MEDIAN_POS_M if robot else 0.05,
        MAX_MEDIAN_ORI_DEG if robot else 6.0,
    )
