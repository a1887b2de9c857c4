"""The campaign's seeded distribution of scenarios: random starts, goals and spheres around a skill.

Scenario k of a campaign with seed S is drawn from `numpy.random.default_rng([S, k])` alone, so
any one of them can be drawn again without the others. What is drawn:

- start (`start_kind`): a demonstration's first pose (1/3), a pose between two demonstrations'
  starts (1/3: positions interpolated, orientations slerped, at u in [0.25, 0.75]) or a pose off
  the demonstrations (1/3: a demo's start moved 2-6 cm and turned up to 10 degrees) that the
  model still reconstructs within the planner's own off-manifold warning (twice the skill's
  training reconstruction errors at their 95th percentile: model.manifold_tolerance);
  every start must be reachable by IK within the joint limits;
- goal: a demonstration's last pose (grasp) or a group's last pose (pour: the start near group
  i's can and the goal group j's pour, (i, j) = the k-th of the 9 pairs, so any 9 consecutive
  runs hold all 9);
- the duration: 1.5 x the time the controller's path timing takes along the obstacle-free
  geodesic, plus 3 s;
- 0-4 spheres (uniform), radius 2-6 cm (uniform), each moving `static`, `linear` (crossing the
  path at a peak speed of 0.05-1.0 m/s; in a third of them it stops on the path instead),
  `circle`, `oscillate` or `wander` (uniform; the moving ones' peak speeds 0.05-1.0 m/s), placed
  near the path (1/2: within radius + 5 cm of a point of the obstacle-free geodesic), near a
  middle link (1/4: links 3-5 at the start configuration) or anywhere in the arm's workspace
  (1/4). A sphere that would overlap the arm's safety margin at t = 0 is drawn again (at most 50
  times, then left out): such a scenario is refused by `run-controller`.

Each scenario is a plain dict that validates as a `sim.scenario.Scenario` and is written as YAML.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from app.pose_checks import workspace_problem
from controller.dynamics import RobotDynamics
from controller.ik import solve_ik
from controller.link_distances import LinkDistances
from controller.quaternion import quat_to_matrix
from controller.robot_config import RobotConfig
from controller.robot_model import RobotModel
from geometry.spheres import Spheres
from model.dataset import DemoDataset
from model.manifold_tolerance import pose_errors
from planner.geodesic import GeodesicPlanner

MOTIONS = ("static", "linear", "circle", "oscillate", "wander")
PLACES = ("path", "path", "link", "random")
SPEED_RANGE = (0.05, 1.0)  # m/s: peak speed of a moving sphere
RADIUS_RANGE = (0.02, 0.06)  # m
MAX_OBSTACLES = 4
SAFETY_MARGIN = 0.03  # m, every drawn scenario's
NEAR_PATH = 0.05  # m beyond the radius: "near the path"
MIDDLE_LINKS = (3, 4, 5)  # capsule indices of panda_link3 .. panda_link5
WORKSPACE = np.array([[0.1, -0.6, 0.05], [0.8, 0.6, 0.8]])  # m: "anywhere" (x, y, z lower; upper)
DURATION_FACTOR, DURATION_SLACK = 1.5, 3.0  # a run lasts 1.5 x the free motion's time + 3 s
REDRAWS = 50
SWEEP_SAMPLES = 40  # configurations of the free motion that the liveness class measures against


@dataclass
class SkillWorld:
    """What the draws of one skill need: its demos, its planner (obstacle-free) and the robot."""

    skill: str
    dataset: DemoDataset
    planner: GeodesicPlanner
    cfg: RobotConfig
    panda: RobotModel
    ik_seed: np.ndarray | None

    def __post_init__(self) -> None:
        self.slices = self.dataset.demo_slices()
        groups = self.dataset.group
        self.groups = (
            np.zeros(len(self.slices), dtype=int)
            if groups is None
            else np.array([int(groups[r[0]]) for r in self.slices])
        )
        self.group_ids = sorted(set(self.groups.tolist()))
        self.distances = LinkDistances(self.panda, self.cfg.capsules)
        self.dyn = RobotDynamics(self.panda)

    def pose(self, row: int) -> np.ndarray:
        ds = self.dataset
        return np.concatenate([ds.position[row], ds.orientation[row]])

    def ik(self, pose: np.ndarray) -> np.ndarray | None:
        seed = np.array(self.cfg.impedance.posture) if self.ik_seed is None else self.ik_seed
        try:
            lo, hi = np.array(self.cfg.position_min), np.array(self.cfg.position_max)
            return solve_ik(self.panda, pose[:3], quat_to_matrix(pose[3:]), seed, lo, hi)
        except ValueError:
            return None

    def sweep(self, q0: np.ndarray, position: np.ndarray, orientation: np.ndarray) -> np.ndarray:
        """(n, 7) the arm's configurations along an obstacle-free motion's TCP poses (N, 3),
        (N, 4): q0 (the start's), then SWEEP_SAMPLES - 1 poses evenly spaced along the rest,
        each by IK from the configuration before, so that they stay in the branch of the arm's
        redundancy it starts in. A pose IK does not reach within the joint limits is left out."""
        lo, hi = np.array(self.cfg.position_min), np.array(self.cfg.position_max)
        rows, q = [np.asarray(q0, dtype=float)], np.asarray(q0, dtype=float)
        for i in np.linspace(0, len(position) - 1, SWEEP_SAMPLES).round().astype(int)[1:]:
            try:
                q = solve_ik(self.panda, position[i], quat_to_matrix(orientation[i]), q, lo, hi)
            except ValueError:
                continue
            rows.append(q)
        return np.array(rows)

    def link_points(self, q0: np.ndarray) -> np.ndarray:
        """(k, 3) the middle links' capsule midpoints at q0, world frame."""
        self.dyn.update(q0, np.zeros(7))
        self.distances.place(self.dyn)
        d = self.distances
        return np.array([0.5 * (d.a_world[i] + d.b_world[i]) for i in MIDDLE_LINKS])


def nominal_time(world: SkillWorld, start: np.ndarray, goal: np.ndarray) -> float:
    """Seconds the controller's path timing takes from `start` to `goal` without obstacles
    (the first path as the skill's planner plans it, unrefined, timed by the same Ruckig
    limits, no robot; the run sets out on its refinement, `path.refine_first`)."""
    from controller.path_timing import PathTiming
    from replanning.replanner import Replanner

    path = Replanner(world.planner, goal, world.cfg.timing).first_path(start, Spheres.empty())
    timing = PathTiming(world.cfg.timing, world.cfg.control_period)
    timing.set_path(path)
    steps = 0
    while not timing.step().done and steps < 600_000:
        steps += 1
    return steps * world.cfg.control_period


def _slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    if q0 @ q1 < 0:
        q1 = -q1
    c = float(np.clip(q0 @ q1, -1.0, 1.0))
    th = np.arccos(c)
    if th < 1e-9:
        return q0.copy()
    q = (np.sin((1 - u) * th) * q0 + np.sin(u * th) * q1) / np.sin(th)
    return q / np.linalg.norm(q)


def _random_rotation(rng: np.random.Generator, max_deg: float) -> np.ndarray:
    """A unit quaternion of a rotation by up to max_deg about a random axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ang = np.radians(rng.uniform(0.0, max_deg))
    return np.concatenate([[np.cos(ang / 2)], np.sin(ang / 2) * axis])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])  # fmt: skip


def _reconstructs(world: SkillWorld, pose: np.ndarray) -> bool:
    """Whether the model reconstructs `pose` within the planner's off-manifold warning."""
    lim = world.planner.off_manifold
    err, deg = pose_errors(world.planner.vae, np.stack([pose, np.r_[pose[:3], -pose[3:]]]))
    return any(not lim.exceeded(e, d) for e, d in zip(err.tolist(), deg.tolist(), strict=True))


def _draw_start(world: SkillWorld, rng: np.random.Generator, group: int | None) -> dict:
    """A start (`kind`, `ref` for the YAML, `pose`, `q0`); from demos of `group` if given."""
    demos = np.arange(len(world.slices))
    if group is not None:
        demos = demos[world.groups == group]
    for _ in range(REDRAWS):
        kind = ("demo", "between", "off")[int(rng.integers(3))]
        k = int(rng.choice(demos))
        first = world.slices[k][0]
        pose = world.pose(first)
        if kind == "demo":
            ref: dict[str, Any] = {"demo": k, "at": "start"}
        elif kind == "between":
            others = demos[demos != k]
            if len(others) == 0:
                continue
            other = world.pose(world.slices[int(rng.choice(others))][0])
            u = rng.uniform(0.25, 0.75)
            pose = np.concatenate([(1 - u) * pose[:3] + u * other[:3],
                                   _slerp(pose[3:], other[3:], u)])  # fmt: skip
            ref = {"pose": _rounded(pose)}
        else:
            step = rng.normal(size=3)
            step *= rng.uniform(0.02, 0.06) / np.linalg.norm(step)
            pose = np.concatenate([pose[:3] + step, _qmul(_random_rotation(rng, 10.0), pose[3:])])
            ref = {"pose": _rounded(pose)}
        if "pose" in ref:
            pose = np.array(ref["pose"], dtype=float)
            pose[3:] /= np.linalg.norm(pose[3:])
            if workspace_problem(pose[:3]) is not None or not _reconstructs(world, pose):
                continue
        q0 = world.ik(pose)
        if q0 is None:
            continue
        return {"kind": kind, "ref": ref, "pose": pose, "q0": q0}
    raise RuntimeError(f"{world.skill}: no start drawn in {REDRAWS} tries")


def _rounded(v: np.ndarray, digits: int = 6) -> list[float]:
    return [round(float(x), digits) for x in v]


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _motion(kind: str, centre: np.ndarray, rng: np.random.Generator, duration: float,
            path: np.ndarray) -> dict:  # fmt: skip
    """One sphere's motion about `centre`; moving ones at a peak speed drawn from SPEED_RANGE."""
    speed = rng.uniform(*SPEED_RANGE)
    c = _rounded(centre)
    if kind == "static":
        return {"type": "static", "position": c}
    if kind == "linear":
        half = rng.uniform(0.2, 0.4)  # m: half the travel
        d = _unit(rng)
        if rng.uniform() < 1 / 3:  # comes in and stops on the path
            a, b = centre - 2 * half * d, centre
        else:  # crosses the path and stops beyond it
            a, b = centre - half * d, centre + half * d
        a[2], b[2] = max(a[2], 0.0), max(b[2], 0.0)
        length = float(np.linalg.norm(b - a))
        T = max(1.875 * length / speed, 0.05)  # the quintic's peak speed is 1.875 L / T
        t0 = rng.uniform(0.0, max(0.6 * duration - T, 0.1))
        return {"type": "linear", "start": _rounded(a), "end": _rounded(b),
                "t_start": round(t0, 3), "t_end": round(t0 + T, 3)}  # fmt: skip
    if kind == "circle":
        r = rng.uniform(0.05, 0.2)
        return {"type": "circle", "center": c, "radius": round(r, 4),
                "period": round(2 * np.pi * r / speed, 4), "axis": _rounded(_unit(rng)),
                "phase": round(rng.uniform(0, 2 * np.pi), 4)}  # fmt: skip
    if kind == "oscillate":
        amp = _unit(rng) * rng.uniform(0.05, 0.2)
        return {"type": "oscillate", "center": c, "amplitude": _rounded(amp),
                "period": round(2 * np.pi * float(np.linalg.norm(amp)) / speed, 4),
                "phase": round(rng.uniform(0, 2 * np.pi), 4)}  # fmt: skip
    extent = rng.uniform(0.05, 0.15, 3)
    # the wander's peak speed is at most sum(amp * w) <= |extent| 2 pi / period_min per axis
    pmin = max(2 * np.pi * float(extent.max()) / speed, 0.5)
    return {"type": "wander", "center": c, "extent": _rounded(extent),
            "period_min": round(pmin, 4), "period_max": round(3 * pmin, 4), "terms": 3,
            "seed": int(rng.integers(0, 2**31))}  # fmt: skip


def _place(where: str, rng: np.random.Generator, path: np.ndarray, links: np.ndarray,
           radius: float) -> np.ndarray:  # fmt: skip
    if where == "path":
        p = path[int(rng.integers(len(path)))]
        return p + _unit(rng) * rng.uniform(0.0, radius + NEAR_PATH)
    if where == "link":
        return links[int(rng.integers(len(links)))] + _unit(rng) * rng.uniform(0.1, 0.2)
    return rng.uniform(WORKSPACE[0], WORKSPACE[1])


def draw_scenario(world: SkillWorld, seed: int, index: int) -> tuple[dict, dict]:
    """(scenario dict, what was drawn) of scenario `index` of the campaign with `seed`; what
    was drawn includes the obstacle-free geodesic's positions (`free_path`) and the arm's
    configurations along it (`free_sweep`: SkillWorld.sweep), which the liveness class is
    measured against."""
    rng = np.random.default_rng([seed, index])
    if world.skill == "pour" or len(world.group_ids) > 1:
        pairs = [(i, j) for i in world.group_ids for j in world.group_ids]
        gi, gj = pairs[index % len(pairs)]
        start = _draw_start(world, rng, gi)
        goal_ref: dict[str, Any] = {"group": gj, "at": "end"}
        goal = world.pose(world.slices[int(np.flatnonzero(world.groups == gj)[0])][-1])
    else:
        start = _draw_start(world, rng, None)
        k = int(rng.integers(len(world.slices)))
        goal_ref = {"demo": k, "at": "end"}
        goal = world.pose(world.slices[k][-1])
    world.planner.set_obstacles()
    geo = world.planner.plan(start["pose"], goal)
    path = geo.position
    duration = round(DURATION_FACTOR * nominal_time(world, start["pose"], goal) + DURATION_SLACK, 1)
    links = world.link_points(start["q0"])
    n_obs = int(rng.integers(0, MAX_OBSTACLES + 1))
    obstacles, drawn = [], []
    for _ in range(n_obs):
        for _ in range(REDRAWS):
            radius = round(float(rng.uniform(*RADIUS_RANGE)), 4)
            kind = MOTIONS[int(rng.integers(len(MOTIONS)))]
            where = PLACES[int(rng.integers(len(PLACES)))]
            centre = _place(where, rng, path, links, radius)
            centre[2] = max(centre[2], 0.0)
            motion = _motion(kind, centre, rng, duration, path)
            spec = {"radius": radius, "motion": motion}
            if _clear_at_start(world, start["q0"], spec):
                obstacles.append(spec)
                drawn.append({"motion": kind, "place": where})
                break
    name = f"{world.skill}_s{seed}_r{index:04d}"
    sc = {
        "name": name,
        "description": f"campaign {seed}, run {index}: {world.skill}, {start['kind']} start, "
        f"{len(obstacles)} spheres",
        "skill": world.skill,
        "duration": float(duration),
        "safety_margin": SAFETY_MARGIN,
        "path": {"type": "geodesic", "start": start["ref"], "goal": goal_ref},
        "obstacles": obstacles,
    }
    sweep = world.sweep(start["q0"], path, geo.orientation)
    return sc, {"start_kind": start["kind"], "obstacles": drawn,
                "free_path": np.round(path, 4).tolist(),
                "free_sweep": np.round(sweep, 5).tolist()}


def _clear_at_start(world: SkillWorld, q0: np.ndarray, spec: dict) -> bool:
    """Whether a sphere keeps the safety margin plus 1 cm from every link at t = 0 (what
    `run-controller` checks, app.run_checks.start_overlap_problem, with room to spare)."""
    from app.run_checks import start_overlap_problem
    from sim.obstacle_motion import ObstacleSpec, motion_at

    o = ObstacleSpec.model_validate(spec)
    p, _, _ = motion_at(o.motion, 0.0)
    z = np.zeros((1, 3))
    obs = Spheres(np.array([p]), z, z.copy(), np.array([o.radius]))
    return start_overlap_problem(world.cfg, q0, obs, SAFETY_MARGIN + 0.01) is None
