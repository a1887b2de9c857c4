"""Paper Sec. IV-A on the shipped grasp and pour skills: the geodesic between a demonstration's
first and last pose reproduces the demonstration (DTW distances), far better than the straight
line in latent space (the Euclidean baseline); the grasp geodesics carry the demonstrated 90
degree turn. Measured on the path a geodesic scenario sets out on, the one the arm is commanded
along where no obstacle bends it (tests.planner.fidelity.scenario_path). The goal: every demo
within 1.5 cm and 5 degrees; the figures are printed and the assertions say what holds."""

from __future__ import annotations

import numpy as np
import pytest

from model.dataset import load_dataset
from planner.latent_graph import LatentGraph
from tests.planner.conftest import PRETRAINED
from tests.planner.fidelity import dtw_distances, scenario_path, total_rotation_deg


def fidelity(name: str, graph: LatentGraph, mirror: LatentGraph) -> np.ndarray:
    """Per demo of the shipped skill `name`: DTW position (m) and orientation (deg) distance of
    the scenario's path and of the straight latent line, total rotation of the path and the
    demo."""
    vae = graph.vae
    ds = load_dataset(PRETRAINED / f"{name}.npz")
    rows = []
    for r in ds.demo_slices():
        x, q = ds.position[r], ds.orientation[r]
        pos, quat, geo = scenario_path(graph, mirror, np.r_[x[0], q[0]], np.r_[x[-1], q[-1]])
        z0, z1 = geo.latent[0], geo.latent[-1]
        line = vae.decode(z0 + np.outer(np.linspace(0.0, 1.0, 200), z1 - z0))
        rows.append((*dtw_distances(pos, quat, x, q), *dtw_distances(line.mu, line.m, x, q),
                     total_rotation_deg(quat), total_rotation_deg(q)))  # fmt: skip
    res = np.array(rows)
    print(f"\n{name}: demo  geodesic mm deg | straight latent line mm deg | rotation geo / demo")
    for k, (gp, gq, lp, lq, rg, rd) in enumerate(res):
        print(f"  {k:2d}  {1e3 * gp:6.1f} {gq:5.1f} | {1e3 * lp:6.1f} {lq:5.1f} | {rg:5.1f} / "
              f"{rd:5.1f}")  # fmt: skip
    geo_mm, geo_deg = 1e3 * res[:, 0], res[:, 1]
    print(f"  within 15 mm: {np.sum(geo_mm <= 15)} of {len(res)}, within 5 deg: "
          f"{np.sum(geo_deg <= 5)} of {len(res)}")  # fmt: skip
    return res


@pytest.fixture(scope="module")
def grasp_results(grasp_graph, grasp_mirror):
    return fidelity("grasp", grasp_graph, grasp_mirror)


@pytest.fixture(scope="module")
def pour_results(pour_graph, pour_mirror):
    return fidelity("pour", pour_graph, pour_mirror)


def test_grasp_geodesics_carry_the_turn(grasp_results):
    rot_geo, rot_demo = grasp_results[:, 4], grasp_results[:, 5]
    assert np.all(rot_demo > 80)  # the demos turn the hand by about 90 degrees
    assert np.all(np.abs(rot_geo - rot_demo) <= 10)


def test_grasp_geodesics_follow_the_demos(grasp_results):
    geo_mm, geo_deg = 1e3 * grasp_results[:, 0], grasp_results[:, 1]
    line_mm = 1e3 * grasp_results[:, 2]
    assert np.all(geo_mm < line_mm) and geo_mm.mean() < 0.5 * line_mm.mean()  # the baseline
    assert np.all(geo_mm <= 15.0)
    # demo 6 was 9.5 degrees off before the refinement (planner.curve_refine): the node path ran
    # 5 node spacings beside its valley; now 4.6
    assert np.all(geo_deg <= 5.0)


def test_pour_geodesics_follow_the_demos(pour_results):
    geo_mm, geo_deg = 1e3 * pour_results[:, 0], pour_results[:, 1]
    line_mm = 1e3 * pour_results[:, 2]
    assert geo_mm.mean() < 0.5 * line_mm.mean()  # the baseline
    # (with the pour model of seed 0, demo 5 was 17.1 mm off: its own encoded curve was 15%
    # longer than the geodesic; configs/skills/pour.yaml)
    assert np.all(geo_mm <= 15.0)
    assert np.all(geo_deg <= 5.0)
