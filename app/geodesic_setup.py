"""What a scenario with a geodesic path needs before it runs: the shipped skill's planner (both
half-planes' graphs) and its start and goal poses, from the scenario or from the skill's demos."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.model_cli import PRETRAINED_DIR
from app.pose_checks import manifold_problem
from model.checkpoint import CheckpointError, load_checkpoint
from model.config_io import ConfigError
from model.dataset import DemoDataset, load_dataset
from model.manifold_tolerance import ManifoldTolerance
from planner.geodesic import GeodesicPlanner
from planner.graph_search import warm_up
from planner.latent_graph import LatentGraph
from planner.numpy_vae import NumpyVAE
from sim.scenario import GeodesicPath, PoseRef, Scenario

PATH_SAMPLES = 100  # decoded poses per geodesic (1-2.5 cm apart on the skills' motions)


@dataclass
class SkillPlanner:
    planner: GeodesicPlanner
    dataset: DemoDataset
    start: np.ndarray  # (7,) pose
    goal: np.ndarray
    ik_seed: np.ndarray | None  # where the skill's demos began their start IK (if recorded)


def resolve_pose(ref: PoseRef, ds: DemoDataset, where: str) -> np.ndarray:
    """The pose a PoseRef names; ConfigError (naming `where`) for a demo or group not there."""
    if ref.pose is not None:
        return np.array(ref.pose, dtype=float)
    slices = ds.demo_slices()
    if ref.demo is not None:
        if ref.demo >= len(slices):
            raise ConfigError(f"{where}.demo: the skill has {len(slices)} demos (got {ref.demo})")
        rows = slices[ref.demo]
    else:
        groups = ds.group if ds.group is not None else np.zeros(len(ds.demo), dtype=int)
        first = [r for r in slices if int(groups[r[0]]) == ref.group]
        if not first:
            raise ConfigError(f"{where}.group: the skill has no demo group {ref.group}")
        rows = first[0]
    k = rows[0] if ref.at == "start" else rows[-1]
    return np.concatenate([ds.position[k], ds.orientation[k]])


def skill_planner(sc: Scenario, source: str) -> SkillPlanner:
    """Load `sc.skill`'s shipped model and dataset and build its planner (about 2 s)."""
    assert isinstance(sc.path, GeodesicPath) and sc.skill is not None
    model_file = PRETRAINED_DIR / f"{sc.skill}.pt"
    if not model_file.exists():
        shipped = sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))
        raise ConfigError(f"{source}: skill: no shipped skill {sc.skill!r} (have {shipped})")
    try:
        model, skill, report = load_checkpoint(model_file)
        tolerance = ManifoldTolerance.of(report, model)
    except (CheckpointError, ValueError) as exc:
        raise ConfigError(f"{source}: skill: {exc}") from None
    if (skill.position_dim, skill.orientation_dim) != (3, 4):
        raise ConfigError(f"{source}: skill: {sc.skill!r} is not a robot skill (3-D positions)")
    ds = load_dataset(PRETRAINED_DIR / f"{sc.skill}.npz")
    start = resolve_pose(sc.path.start, ds, f"{source}: path.start")
    goal = resolve_pose(sc.path.goal, ds, f"{source}: path.goal")
    vae = NumpyVAE(model)
    for end, pose in (("start", start), ("goal", goal)):
        if (why := manifold_problem(vae, tolerance, pose)) is not None:
            raise ConfigError(f"{source}: path.{end}: {why}")
    warm_up()
    planner = GeodesicPlanner(vae, LatentGraph(vae), samples=PATH_SAMPLES,
                              off_manifold=tolerance.warn,
                              mirror=LatentGraph(vae, half=-1),
                              refine_iterations=sc.path.refine_iterations)  # fmt: skip
    seed = skill.demos.get("ik_seed") if isinstance(skill.demos, dict) else None
    return SkillPlanner(planner, ds, start, goal, None if seed is None else np.array(seed, float))
