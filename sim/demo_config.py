"""Typed schema of the `scene` and `demos` parts of a robot skill YAML (`configs/skills/*.yaml`).

`model.skill_config.SkillConfig` keeps those two parts as free-form dicts (the model never reads
them); `demo_parts` validates them into the objects below and cross-checks them (the demos name
objects of the scene, the grasp height fits the can, ...). Every error is a `ConfigError` naming
`configs/skills/<name>.yaml`, the key and the reason. Units SI, angles in degrees where the key says
`_deg`, yaw angles about the world z axis. "Jitter" values are half-widths of uniform draws.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from model.config_io import ConfigError, StrictModel, validate
from model.skill_config import SkillConfig

Vec3 = tuple[float, float, float]
Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(ge=0, le=1)]
RelJitter = Annotated[float, Field(ge=0, le=0.5)]  # relative, uniform in [1 - j, 1 + j]
AngleJitter = Annotated[float, Field(ge=0, le=20)]  # degrees
Duration = Annotated[float, Field(gt=0, le=30)]

TABLE_X = (-0.35, 1.05)  # the table top of sim.panda_scene (the robot base at the origin)
TABLE_Y = (-0.8, 0.8)
REACH = (0.25, 0.8)  # m: horizontal distance of an object from the robot base


# ----------------------------------------------------------------------------- scene
class SceneObject(StrictModel):
    """An upright cylinder standing on the table: a can (graspable) or a cup (pour target)."""

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=32)
    kind: Literal["can", "cup"]
    position: tuple[float, float]  # x, y of the axis, m
    radius: Annotated[float, Field(ge=0.015, le=0.08)]
    height: Annotated[float, Field(ge=0.04, le=0.3)]

    @model_validator(mode="after")
    def _on_table(self) -> SceneObject:
        x, y = self.position
        r = self.radius
        if not (TABLE_X[0] + r <= x <= TABLE_X[1] - r and TABLE_Y[0] + r <= y <= TABLE_Y[1] - r):
            raise ValueError(f"position ({x}, {y}) is not on the table x {TABLE_X}, y {TABLE_Y}")
        d = math.hypot(x, y)
        if not REACH[0] <= d <= REACH[1]:
            raise ValueError(
                f"position ({x}, {y}) is {d:.3f} m from the robot base, outside {REACH} m"
            )
        return self


class SceneSpec(StrictModel):
    objects: tuple[SceneObject, ...] = Field(min_length=1, max_length=12)

    @field_validator("objects")
    @classmethod
    def _apart(cls, v: tuple[SceneObject, ...]) -> tuple[SceneObject, ...]:
        names = [o.name for o in v]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise ValueError(f"object name {n!r} is used twice")
        for i, a in enumerate(v):
            for b in v[:i]:
                gap = math.dist(a.position, b.position) - a.radius - b.radius
                if gap < 0.05:
                    raise ValueError(
                        f"{a.name} and {b.name} are {gap:.3f} m apart (at least 0.05 m needed)"
                    )
        return v

    def object(self, name: str) -> SceneObject:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)


# ----------------------------------------------------------------------------- demos
class TimingSpec(StrictModel):
    """The controller's Cartesian timing limits used for a demo (Ruckig re-times the path).

    Angular limits follow from the linear ones with robot.yaml's ratio v_max / omega_max. Each
    demo draws its own factor in [1 - jitter, 1 + jitter] for speed and acceleration.
    """

    speed: Pos  # m/s, max TCP speed
    acceleration: Pos  # m/s^2
    jerk: Pos  # on the scaled arc length
    jitter: RelJitter = 0.15


class ViaPoint(StrictModel):
    """A via-point at fraction `at` of the straight line between a segment's ends, plus `offset`."""

    at: Annotated[float, Field(gt=0, lt=1)]
    offset: Vec3 = (0.0, 0.0, 0.0)
    jitter: Annotated[float, Field(ge=0, le=0.1)] = 0.0  # m per axis


class StartSpec(StrictModel):
    """Where a demo starts: demo k near `centres[k % len(centres)]` (a pour group with its own
    `start` starts there instead), hand horizontal.

    The start orientation is the side orientation with approach axis (hand z) at world yaw
    `yaw_deg`, turned by `twist_deg` about that axis, then by a random rotation of at most
    `orientation_jitter_deg`.
    """

    centres: tuple[Vec3, ...] = ()
    position_jitter: Annotated[float, Field(ge=0, le=0.1)] = 0.02
    yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 90.0
    twist_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    orientation_jitter_deg: AngleJitter = 5.0

    @field_validator("centres")
    @classmethod
    def _above_table(cls, v: tuple[Vec3, ...]) -> tuple[Vec3, ...]:
        for i, c in enumerate(v):
            _check_start_centre(c, f"centres[{i}]")
        return v


def _check_start_centre(c: Vec3, key: str) -> None:
    if not 0.1 <= c[2] <= 0.8:
        raise ValueError(f"{key}: height {c[2]} m must be in [0.1, 0.8]")
    d = math.hypot(c[0], c[1])
    if not 0.2 <= d <= 0.8:
        raise ValueError(f"{key}: {d:.3f} m from the base, outside [0.2, 0.8]")


class ReachSpec(StrictModel):
    """Start to pre-grasp: a minimum-jerk spline through via-points, turning the hand meanwhile."""

    duration: Duration
    via: tuple[ViaPoint, ...] = ()
    rotate: tuple[Fraction, Fraction] = (0.1, 0.9)  # part of the reach in which the hand turns

    @field_validator("rotate")
    @classmethod
    def _window(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] < v[1]:
            raise ValueError("rotate: the start fraction must be below the end fraction")
        return v


class GraspSpec(StrictModel):
    """Side grasp: the TCP ends on the can's axis at `height`, approaching horizontally.

    The approach axis (hand z) has world yaw = bearing of the can from the robot base +
    `yaw_from_bearing_deg`; the gripper's closing direction (hand y) is horizontal and the hand x
    axis points down (turned by `twist_deg` about the approach axis). The last `standoff` metres
    are a straight horizontal approach lasting `approach_duration`, entered at `entry_speed` x
    standoff / approach_duration.
    """

    height: Pos  # m, TCP above the table top
    yaw_from_bearing_deg: Annotated[float, Field(ge=-180, le=180)] = 90.0
    twist_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0  # 180: hand x up
    standoff: Annotated[float, Field(ge=0.03, le=0.3)] = 0.12
    approach_duration: Duration = 1.0
    entry_speed: Annotated[float, Field(ge=0, le=1.5)] = 1.0
    position_jitter: Annotated[float, Field(ge=0, le=0.02)] = 0.003  # m per axis
    yaw_jitter_deg: AngleJitter = 3.0
    pitch_jitter_deg: AngleJitter = 2.0
    roll_jitter_deg: AngleJitter = 3.0
    dwell: Annotated[float, Field(ge=0, le=5)] = 0.3  # s at rest at the grasp


class DemoSpecBase(StrictModel):
    count: Annotated[int, Field(ge=1, le=100)]  # demos per group
    seed_offset: Annotated[int, Field(ge=0)] = 0
    max_attempts: Annotated[int, Field(ge=1, le=10)] = 3  # redraws of a demo that is not clean
    timing: TimingSpec
    duration_jitter: RelJitter = 0.15  # every scripted duration
    settle_time: Annotated[float, Field(ge=0, le=5)] = 0.3  # s at the start pose, not recorded
    ik_seed: tuple[float, float, float, float, float, float, float]  # rad: start IK begins here
    start: StartSpec
    reach: ReachSpec
    grasp: GraspSpec


class GraspDemos(DemoSpecBase):
    """`grasp`: reach one can from varied starts for a side grasp (paper Sec. V-A)."""

    type: Literal["grasp"]
    target: str  # a can of the scene


class PourGroup(StrictModel):
    """Group i takes `can` to `cup`; its demos start near `start` if given, else at the shared
    `start.centres` in turn (jitter and orientation from `start` either way)."""

    can: str
    cup: str
    start: Vec3 | None = None

    @field_validator("start")
    @classmethod
    def _start_above_table(cls, v: Vec3 | None) -> Vec3 | None:
        if v is not None:
            _check_start_centre(v, "start")
        return v


class LiftSpec(StrictModel):
    """Straight up from the grasp by `height`, leaving at `exit_speed` x height / duration."""

    height: Annotated[float, Field(ge=0.02, le=0.4)]
    duration: Duration
    exit_speed: Annotated[float, Field(ge=0, le=1.5)] = 1.0


class CarrySpec(StrictModel):
    """Lift point to the pour pose: a minimum-jerk spline through via-points.

    The hand yaws to the pour yaw during `rotate` (fractions of the carry), the can upright;
    the tilt runs from fraction `tilt_from` to the end.
    """

    duration: Duration
    via: tuple[ViaPoint, ...] = ()
    rotate: tuple[Fraction, Fraction] = (0.1, 0.6)
    tilt_from: Fraction = 0.6

    @model_validator(mode="after")
    def _order(self) -> CarrySpec:
        if not self.rotate[0] < self.rotate[1] <= self.tilt_from < 1.0:
            raise ValueError("need rotate[0] < rotate[1] <= tilt_from < 1")
        return self


class PourSpec(StrictModel):
    """The pour pose: the can tilted about the horizontal approach axis, its mouth over the cup.

    Approach axis yaw = bearing of the cup + `yaw_from_bearing_deg`; `tilt_side` says where the
    mouth turns to, seen along the approach axis. The mouth centre ends `mouth_height` above the
    cup's rim on the cup's axis (plus `position_jitter`).
    """

    tilt_deg: Annotated[float, Field(ge=90, le=150)]
    tilt_jitter_deg: AngleJitter = 5.0
    tilt_side: Literal["left", "right"]
    yaw_from_bearing_deg: Annotated[float, Field(ge=-180, le=180)] = 90.0
    yaw_jitter_deg: AngleJitter = 3.0
    mouth_height: Annotated[float, Field(ge=0.02, le=0.3)] = 0.08
    position_jitter: Annotated[float, Field(ge=0, le=0.03)] = 0.005  # m per axis
    dwell: Annotated[float, Field(ge=0, le=5)] = 0.3  # s recorded at the pour pose


class PourDemos(DemoSpecBase):
    """`pour`: for each group i, reach can i, lift it, carry it to cup i and pour (paper Fig. 6)."""

    type: Literal["pour"]
    groups: tuple[PourGroup, ...] = Field(min_length=1, max_length=8)
    lift: LiftSpec
    carry: CarrySpec
    pour: PourSpec


DemoSpec = GraspDemos | PourDemos


class _GraspParts(StrictModel):
    scene: SceneSpec
    demos: GraspDemos


class _PourParts(StrictModel):
    scene: SceneSpec
    demos: PourDemos


_PARTS: dict[str, type[_GraspParts] | type[_PourParts]] = {
    "grasp": _GraspParts,
    "pour": _PourParts,
}


def skill_source(skill: SkillConfig) -> str:
    """The file a skill was read from, for error messages (its shipped file if not read)."""
    return skill._source or f"configs/skills/{skill.name}.yaml"


def demo_parts(skill: SkillConfig, source: str | None = None) -> tuple[SceneSpec, DemoSpec]:
    """Validate a robot skill's `scene` and `demos` dicts; ConfigError names file, key, reason."""
    source = source or skill_source(skill)
    if (skill.position_dim, skill.orientation_dim) != (3, 4):
        raise ConfigError(
            f"{source}: position_dim: robot demos record 3-D positions and (w,x,y,z) "
            f"quaternions (need position_dim 3, orientation_dim 4)"
        )
    kind: Any = skill.demos.get("type") if isinstance(skill.demos, dict) else None
    if kind not in _PARTS:
        raise ConfigError(
            f"{source}: demos.type: must be one of {', '.join(_PARTS)} (got {kind!r})"
        )
    parts = validate({"scene": skill.scene, "demos": skill.demos}, _PARTS[kind], source)
    _cross_check(parts.scene, parts.demos, source)
    return parts.scene, parts.demos


def _need(scene: SceneSpec, name: str, kind: str, key: str, source: str) -> SceneObject:
    try:
        obj = scene.object(name)
    except KeyError:
        raise ConfigError(f"{source}: {key}: no object named {name!r} in scene.objects") from None
    if obj.kind != kind:
        raise ConfigError(f"{source}: {key}: {name!r} is a {obj.kind}, a {kind} is needed")
    return obj


def _cross_check(scene: SceneSpec, demos: DemoSpec, source: str) -> None:
    if isinstance(demos, GraspDemos):
        cans = [_need(scene, demos.target, "can", "demos.target", source)]
        if not demos.start.centres:
            raise ConfigError(f"{source}: demos.start.centres: at least one start is needed")
    else:
        if not demos.start.centres and any(g.start is None for g in demos.groups):
            raise ConfigError(
                f"{source}: demos.start.centres: needed for the groups without their own start"
            )
        cans = []
        for i, g in enumerate(demos.groups):
            cans.append(_need(scene, g.can, "can", f"demos.groups[{i}].can", source))
            _need(scene, g.cup, "cup", f"demos.groups[{i}].cup", source)
        if len({g.can for g in demos.groups}) != len(demos.groups):
            raise ConfigError(f"{source}: demos.groups: every group needs its own can")
    for can in cans:
        h = demos.grasp.height
        if not 0.3 * can.height <= h <= can.height - 0.02:
            raise ConfigError(
                f"{source}: demos.grasp.height: {h} m does not fit can {can.name!r} of height "
                f"{can.height} m (need {0.3 * can.height:.3f} to {can.height - 0.02:.3f})"
            )


class ToyDemos(StrictModel):
    """`demos` of the analytic toy skill (toy_jc): how many J/C curves, how many points each."""

    type: Literal["analytic_jc"]
    count: Annotated[int, Field(ge=1, le=1000)] = 7
    points: Annotated[int, Field(ge=2, le=100_000)] = 100


def toy_demo_spec(skill: SkillConfig, source: str) -> ToyDemos:
    """Validate the toy skill's `demos` (ConfigError naming file, key, reason)."""
    parts = validate({"demos": skill.demos}, _ToyParts, source)
    return parts.demos


class _ToyParts(StrictModel):
    demos: ToyDemos
