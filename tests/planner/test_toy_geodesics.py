"""Paper Fig. 4-5 on toy_jc: geodesics between demo ends stay on the data, unlike the straight
line in latent space (the goal: mean distance to the nearest training point at most a third)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from model.checkpoint import load_checkpoint
from model.dataset import load_dataset
from planner.geodesic import GeodesicPlanner
from planner.latent_graph import LatentGraph
from planner.numpy_vae import NumpyVAE
from tests.planner.conftest import PRETRAINED


def test_toy_geodesics_stay_on_the_data():
    vae = NumpyVAE(load_checkpoint(PRETRAINED / "toy_jc.pt")[0])
    ds = load_dataset(PRETRAINED / "toy_jc.npz")
    planner = GeodesicPlanner(vae, LatentGraph(vae, size=100))
    tree = cKDTree(ds.position)
    geo_d, line_d = [], []
    for rows in ds.demo_slices():
        start = np.r_[ds.position[rows[0]], ds.orientation[rows[0]]]
        goal = np.r_[ds.position[rows[-1]], ds.orientation[rows[-1]]]
        geo = planner.plan(start, goal)
        z0 = geo.latent[0]
        z1 = geo.latent[-1]
        line = vae.decode(z0 + np.outer(np.linspace(0, 1, 200), z1 - z0)).mu  # Euclidean baseline
        geo_d.append(tree.query(geo.position)[0].mean())
        line_d.append(tree.query(line)[0].mean())
    ratio = np.mean(geo_d) / np.mean(line_d)
    print(
        f"\ntoy_jc: mean distance to the nearest training point, geodesic "
        f"{1e3 * np.mean(geo_d):.1f}e-3 vs straight latent line {1e3 * np.mean(line_d):.1f}e-3 "
        f"(ratio {ratio:.2f})"
    )
    assert ratio <= 1 / 3
