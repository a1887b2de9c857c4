"""Typed schema of a scenario YAML (`configs/scenarios/*.yaml`) and its seeded variations."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from model.config_io import CONFIG_DIR, ConfigError, StrictModel, load_config
from sim.faults import Fault
from sim.obstacle_motion import ObstacleSpec, ScriptedObstacles

Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Pose = tuple[float, float, float, float, float, float, float]  # x, y, z, qw, qx, qy, qz


def _unit_quat(pose: Pose, where: str) -> Pose:
    q = np.array(pose[3:])
    n = float(np.linalg.norm(q))
    if abs(n - 1.0) > 1e-3:
        raise ValueError(f"{where}: quaternion (w,x,y,z) must be unit length (norm {n:.4f})")
    return (*pose[:3], *(q / n))  # type: ignore[return-value]


class StartSpec(StrictModel):
    """Start as a joint configuration (7 rad) or a TCP pose (solved by IK from the posture)."""

    joint: tuple[float, float, float, float, float, float, float] | None = None
    pose: Pose | None = None

    @model_validator(mode="after")
    def _one(self) -> StartSpec:
        if (self.joint is None) == (self.pose is None):
            raise ValueError("give exactly one of `joint` or `pose`")
        if self.pose is not None:
            object.__setattr__(self, "pose", _unit_quat(self.pose, "pose"))
        return self


class WaypointPath(StrictModel):
    """Straight lines in position and slerp in orientation between consecutive poses."""

    type: Literal["waypoints"]
    poses: tuple[Pose, ...] = Field(min_length=1)

    @field_validator("poses")
    @classmethod
    def _units(cls, v: tuple[Pose, ...]) -> tuple[Pose, ...]:
        return tuple(_unit_quat(p, f"poses[{i}]") for i, p in enumerate(v))


class PoseRef(StrictModel):
    """A pose of a geodesic path: given (`pose`), or the first or last pose of a demonstration
    of the skill (`demo`: its index; `group`: the first demo of that group)."""

    pose: Pose | None = None
    demo: Annotated[int, Field(ge=0)] | None = None
    group: Annotated[int, Field(ge=0)] | None = None
    at: Literal["start", "end"] = "start"

    @model_validator(mode="after")
    def _one(self) -> PoseRef:
        if sum(v is not None for v in (self.pose, self.demo, self.group)) != 1:
            raise ValueError("give exactly one of `pose`, `demo` or `group`")
        if self.pose is not None:
            object.__setattr__(self, "pose", _unit_quat(self.pose, "pose"))
        return self


class GeodesicPath(StrictModel):
    """The skill's geodesic from `start` to `goal`, re-planned every `replan_period` seconds
    while obstacles move; obstacles enter the planner as spheres of radius + `inflate` with cost
    scale `eta`, kept out by `clearance` beyond that (hard mode) when the manifold allows. With
    `keep_clear` a re-plan is made only when a sphere comes into the tracked path's keep-out."""

    type: Literal["geodesic"]
    start: PoseRef
    goal: PoseRef
    eta: Annotated[float, Field(ge=0, le=1e3)] = 20.0
    inflate: Annotated[float, Field(ge=0, le=0.3)] = 0.08
    # the graph is cut at 1.5 x this beyond the inflated radius (planner.latent_graph.CUT_FACTOR)
    clearance: Annotated[float, Field(ge=0, le=0.1)] = 0.015
    replan_period: Annotated[float, Field(ge=0.001, le=1.0)] = 0.01
    keep_clear: bool = True  # False: re-plan whenever an obstacle moved
    # m/s: spheres faster than this are left to the safety filter, not planned round (None:
    # every sphere is planned round; docs/safety.md, "Reaching the goal", weighs the two)
    plan_speed: Annotated[float, Field(gt=0)] | None = None
    # a moving sphere's keep-out holds only as far ahead as the arm gets before the sphere has
    # moved by its planner radius, and only until it has (controller.replanner.ReplanSettings)
    horizon: bool = True
    obstacle_metric: bool = True  # False: straight pose interpolation, no planner (a baseline)
    # steps of the geodesic's refinement (planner.curve_refine) in the scenario's re-plans; 0:
    # none, as by default: with 10, fewer campaign runs came to the goal (the refined curves of
    # consecutive re-plans differ more; docs/usage.md)
    refine_iterations: Annotated[int, Field(ge=0, le=100)] = 0
    # the same for the path the arm sets out on (the first plan, and each new leg's): so the arm
    # follows the refined geodesic wherever no obstacle makes a re-plan bend the path
    refine_first: Annotated[int, Field(ge=0, le=100)] = 10


class Replacement(StrictModel):
    """Replace the path mid-motion (tests the timing's continuity): at time `at`, new poses."""

    at: Pos
    poses: tuple[Pose, ...] = Field(min_length=1)


class Jitter(StrictModel):
    """How much a seed moves the obstacles: a time shift and a position offset per obstacle."""

    time: NonNeg = 0.0  # s, uniform in [-time, time]
    position: NonNeg = 0.0  # m, uniform per axis in [-position, position]


class Scenario(StrictModel):
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=64)  # the run folder's
    description: str = ""
    duration: Annotated[float, Field(gt=0, le=600)]
    safety_margin: Annotated[float, Field(ge=0, le=0.2)]
    skill: str | None = Field(default=None, pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=64)
    start: StartSpec | None = None  # a geodesic path starts at its own start pose
    path: Annotated[WaypointPath | GeodesicPath, Field(discriminator="type")]
    replace_path: Replacement | None = None
    obstacles: tuple[ObstacleSpec, ...] = ()
    jitter: Jitter = Jitter()
    max_linear_velocity: Pos | None = None  # overrides robot.yaml's timing limit if lower
    goal_position_tolerance: Pos = 0.01
    goal_orientation_tolerance_deg: Pos = 5.0
    faults: tuple[Fault, ...] = ()  # fault injection (sim.faults)
    repeat: bool = False  # at the goal, back to the start, and so on (a geodesic with obstacles)

    @model_validator(mode="after")
    def _faults_fit(self) -> Scenario:
        for k, f in enumerate(self.faults):
            if hasattr(f, "obstacle") and f.obstacle >= len(self.obstacles):
                raise ValueError(f"faults[{k}].obstacle: no obstacle {f.obstacle} (the scenario "
                                 f"has {len(self.obstacles)})")  # fmt: skip
        for kind in ("planner_killed", "planner_delay", "sensor_noise"):
            if sum(f.type == kind for f in self.faults) > 1:
                raise ValueError(f"faults: at most one {kind}")
        return self

    @model_validator(mode="after")
    def _times_fit(self) -> Scenario:
        """What is to happen at a time must happen within the run, or it would silently not."""
        timed = [(f"faults[{k}].at", f.at) for k, f in enumerate(self.faults) if hasattr(f, "at")]
        if self.replace_path is not None:
            timed.append(("replace_path.at", self.replace_path.at))
        for key, at in timed:
            if at >= self.duration:
                raise ValueError(f"{key}: {at:g} s is not before the run ends (duration "
                                 f"{self.duration:g} s)")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _path_needs(self) -> Scenario:
        if self.repeat and not (isinstance(self.path, GeodesicPath) and self.path.obstacle_metric):
            raise ValueError("repeat: needs a geodesic path with its obstacle metric")
        if isinstance(self.path, GeodesicPath):
            if self.skill is None:
                raise ValueError("skill: a geodesic path needs the skill it is planned on")
            if self.start is not None:
                raise ValueError("start: a geodesic path starts at path.start; remove `start`")
        elif self.start is None:
            raise ValueError("start: a waypoint path needs a start (joint or pose)")
        return self

    def scripted_obstacles(self, seed: int) -> ScriptedObstacles:
        rng = np.random.default_rng(seed)
        k = len(self.obstacles)
        shift = rng.uniform(-self.jitter.time, self.jitter.time, size=k)
        offset = rng.uniform(-self.jitter.position, self.jitter.position, size=(k, 3))
        return ScriptedObstacles(list(self.obstacles), shift, offset)


def with_groups(sc: Scenario, from_group: int | None, to_group: int | None) -> Scenario:
    """`sc` with its geodesic's start and/or goal moved to the first demo of another group
    (`run-controller --from-group I --to-group J`: pour_free's 9 can-to-cup pairs)."""
    if from_group is None and to_group is None:
        return sc
    if not isinstance(sc.path, GeodesicPath):
        raise ConfigError(f"{sc.name}: --from-group/--to-group need a geodesic path")
    path = sc.path
    if from_group is not None:
        path = path.model_copy(update={"start": PoseRef(group=from_group, at="start")})
    if to_group is not None:
        path = path.model_copy(update={"goal": PoseRef(group=to_group, at="end")})
    return sc.model_copy(update={"path": path})


SCENARIO_DIR = CONFIG_DIR / "scenarios"
DEFAULT_SCENARIO = "grasp_moving_obstacle"


def resolve_scenario_path(name_or_path: str) -> Path:
    """A file path, or the name of a shipped scenario (`configs/scenarios/<name>.yaml`)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    return SCENARIO_DIR / f"{name_or_path}.yaml"


def load_scenario(name_or_path: str) -> Scenario:
    return load_config(resolve_scenario_path(name_or_path), Scenario)
