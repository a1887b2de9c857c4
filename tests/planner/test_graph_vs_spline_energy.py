"""The graph geodesic against the slower spline-energy geodesic (paper eq. 13) on the same end
points: 10 random pairs of grasp demonstration poses. The goal: the Riemannian lengths
within 5% on all. The node path alone was within 5% on 8 (the others 5.8% and 12.9% longer, at
G = 150 and 200 too: the valleys, h = 0.052, are narrower than the grid's spacing, 0.046 x
0.080, and run at slants its 8 directions only approximate); the planner's refinement of the
smoothed curve (planner.curve_refine) brings all 10 within 2%, some below the spline's length
(its 10 control points cannot follow every bend of a valley)."""

from __future__ import annotations

import numpy as np

from model.dataset import load_dataset
from planner.curve_length import segment_lengths
from planner.geodesic import GeodesicPlanner
from planner.spline_energy import spline_energy_geodesic
from tests.planner.conftest import PRETRAINED


def test_graph_length_close_to_spline_energy(grasp_graph, grasp_mirror):
    vae = grasp_graph.vae
    planner = GeodesicPlanner(vae, grasp_graph, samples=200, mirror=grasp_mirror)
    planner.set_obstacles()
    ds = load_dataset(PRETRAINED / "grasp.npz")
    pairs = np.random.default_rng(0).choice(len(ds.position), size=(10, 2), replace=False)
    ratios = []
    for a, b in pairs:
        geo = planner.plan(np.r_[ds.position[a], ds.orientation[a]],
                           np.r_[ds.position[b], ds.orientation[b]])  # fmt: skip
        _, spline_length = spline_energy_geodesic(vae, geo.latent, n_control=10, samples=200,
                                                  max_iter=300)  # fmt: skip
        # both on the model's decoder (the planner's own length is on the graph's interpolated
        # field, which smooths sigma's peaks: it put pair 5 within 3%, decoded it is 12.9% over)
        ratios.append(segment_lengths(vae.decode(geo.latent)).sum() / spline_length)
    ratios = np.array(ratios)
    print(f"\ngraph / spline-energy length on 10 grasp pairs: {np.round(ratios, 3)}; "
          f"within 5%: {np.sum(ratios <= 1.05)}")  # fmt: skip
    assert np.all(ratios > 0.9)  # the two lengths are measured alike
    assert np.all(ratios <= 1.05)
