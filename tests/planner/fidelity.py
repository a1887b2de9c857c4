"""The path a geodesic scenario sets out on, for the fidelity tests (the measures themselves are
planner.path_fidelity's)."""

from __future__ import annotations

import numpy as np

from planner.path_fidelity import dtw_distances, orientation_angle_deg, total_rotation_deg

__all__ = ["dtw_distances", "orientation_angle_deg", "scenario_path", "total_rotation_deg"]


def scenario_path(graph, mirror, start: np.ndarray, goal: np.ndarray, samples: int = 200):
    """The path a geodesic scenario sets out on from `start` to `goal` with no obstacle near:
    the skill's planner as app.geodesic_setup builds it (PATH_SAMPLES poses, both half-planes),
    its first plan refined by the scenario default `path.refine_first`, the decoder's end
    offsets faded out and the controller's PosePath fitted through it (Replanner.first_path).
    Returns (positions (samples, 3), quaternions (samples, 4) at even arc length along that
    PosePath, the Geodesic it was fitted to)."""
    from app.geodesic_setup import PATH_SAMPLES
    from controller.robot_config import load_robot_config
    from geometry.spheres import Spheres
    from planner.geodesic import GeodesicPlanner
    from replanning.replanner import Replanner, ReplanSettings
    from sim.scenario import GeodesicPath

    planner = GeodesicPlanner(graph.vae, graph, samples=PATH_SAMPLES, mirror=mirror,
                              refine_iterations=GeodesicPath.model_fields["refine_iterations"]
                              .default)  # fmt: skip
    planner.set_obstacles()
    settings = ReplanSettings(refine_first=GeodesicPath.model_fields["refine_first"].default)
    rp = Replanner(planner, goal, load_robot_config(None).timing, settings)
    path = rp.first_path(start, Spheres.empty())
    poses = path.poses(np.linspace(0.0, path.length, samples))
    return poses[:, :3], poses[:, 3:], rp.geodesic
