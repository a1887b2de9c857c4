"""Multi-mode pouring (paper Fig. 6) on the shipped pour skill: from the grasp of can i to the
pour pose over cup j, for all 9 pairs. The figures are printed. The goal: for every pair
a geodesic exist that stays within 3 cm of the demonstrations: the direct geodesic does, for
all 9 (the pour model trained with seed 0 left can 2 to cups 0 and 1 up to 38 mm off, where
groups 2's and 1's carries run 7-10 cm apart; configs/skills/pour.yaml), measured on the path a
geodesic scenario sets out on (tests.planner.fidelity.scenario_path). The geodesics through
a via point where group i's and group j's demonstrations meet (the crossing) stay within 3 cm
too. Asserted: each geodesic ends at its cup in the pouring orientation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from model.dataset import load_dataset
from planner.geodesic import GeodesicPlanner
from tests.planner.conftest import PRETRAINED
from tests.planner.fidelity import orientation_angle_deg, scenario_path

CANS = [(0.283, 0.238), (0.398, 0.334), (0.513, 0.431)]  # configs/skills/pour.yaml, can 0-2
GRASP_HEIGHT = 0.10


@pytest.fixture(scope="module")
def pour(pour_graph, pour_mirror):
    planner = GeodesicPlanner(pour_graph.vae, pour_graph, samples=200, mirror=pour_mirror)
    planner.set_obstacles()
    return planner, load_dataset(PRETRAINED / "pour.npz"), (pour_graph, pour_mirror)


def test_every_can_to_every_cup(pour):
    planner, ds, graphs = pour
    tree = cKDTree(ds.position)
    demos = ds.demo_slices()
    first_of_group = {int(ds.group[r[0]]): r for r in reversed(demos)}
    lines, far, through = [], [], []
    for i, can in enumerate(CANS):
        r = first_of_group[i]
        k = r[np.argmin(np.linalg.norm(ds.position[r] - np.r_[can, GRASP_HEIGHT], axis=1))]
        start = np.r_[ds.position[k], ds.orientation[k]]
        for j in range(len(CANS)):
            end = first_of_group[j][-1]
            goal = np.r_[ds.position[end], ds.orientation[end]]
            pos, quat, geo = scenario_path(*graphs, start, goal)
            _reaches(geo, goal)
            assert np.linalg.norm(pos[-1] - goal[:3]) < 1e-6
            assert orientation_angle_deg(quat[-1], goal[3:]) < 1e-3
            z0, z1 = geo.latent[0], geo.latent[-1]
            line = planner.vae.decode_position(z0 + np.outer(np.linspace(0, 1, 200), z1 - z0))
            d_geo, d_line = tree.query(pos)[0], tree.query(line)[0]
            far.append(d_geo.max())
            lines.append(
                f"  can {i} -> cup {j}: largest distance to the data {1e3 * d_geo.max():.1f} mm"
                f" (mean {1e3 * d_geo.mean():.1f}; straight latent line {1e3 * d_line.mean():.1f})"
            )
            if i != j:
                via = crossing(ds, i, j)
                geo = planner.plan(start, goal, via=[np.r_[ds.position[via], ds.orientation[via]]])
                _reaches(geo, goal)
                through.append(tree.query(geo.position)[0].max())
                lines[-1] += f"; through the crossing {1e3 * through[-1]:.1f} mm"
    print("\npour, 9 (can, cup) pairs:\n" + "\n".join(lines))
    print(f"  within 3 cm of the data all along: {sum(d <= 0.03 for d in far)} of 9 directly, "
          f"{sum(d <= 0.03 for d in through)} of 6 through the crossing")  # fmt: skip
    assert max(far) <= 0.03
    assert max(through) <= 0.03


def _reaches(geo, goal: np.ndarray) -> None:
    assert not geo.warnings
    assert np.linalg.norm(geo.position[-1] - goal[:3]) < 0.02
    assert orientation_angle_deg(geo.orientation[-1], goal[3:]) < 5.0


def crossing(ds, i: int, j: int) -> int:
    """The row of group i's demonstrations nearest to group j's: position distance plus 1 mm per
    degree of orientation between them."""
    rows = [np.concatenate([r for r in ds.demo_slices() if ds.group[r[0]] == g]) for g in (i, j)]
    dist, nearest = cKDTree(ds.position[rows[1]]).query(ds.position[rows[0]])
    deg = orientation_angle_deg(ds.orientation[rows[0]], ds.orientation[rows[1][nearest]])
    return int(rows[0][np.argmin(dist + 1e-3 * deg)])
