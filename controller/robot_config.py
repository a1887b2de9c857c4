"""Typed schema of `configs/robots/*.yaml`: limits, TCP, gains, timing, QP, collision capsules."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from model.config_io import CONFIG_DIR, StrictModel, load_config

Pos = Annotated[float, Field(gt=0)]
Vec3 = tuple[float, float, float]
Vec7 = tuple[float, float, float, float, float, float, float]


class Capsule(StrictModel):
    """A capsule in a link's frame: the segment a-b swept by a sphere of `radius` (m)."""

    link: str
    a: Vec3
    b: Vec3
    radius: Pos
    name: str = ""

    @property
    def label(self) -> str:
        return self.name or self.link


class ImpedanceGains(StrictModel):
    """Cartesian impedance: K per axis, D = 2 zeta sqrt(K Lambda_ii), null-space posture."""

    stiffness_translation: Pos = 1500.0  # N/m
    stiffness_rotation: Pos = 80.0  # Nm/rad
    damping_ratio: Pos = 1.0
    nullspace_stiffness: Annotated[float, Field(ge=0)] = 10.0  # Nm/rad
    nullspace_damping_ratio: Pos = 1.0
    posture: Vec7 = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)


class TimingLimits(StrictModel):
    """Cartesian limits that the Ruckig path timing must keep for the commanded TCP."""

    max_linear_velocity: Pos = 0.25  # m/s
    max_angular_velocity: Pos = 1.0  # rad/s
    max_linear_acceleration: Pos = 1.0  # m/s^2
    max_angular_acceleration: Pos = 4.0  # rad/s^2
    max_jerk: Pos = 10.0  # (m/s^3, on the scaled arc length)
    # the command waits for the TCP: full speed while the TCP lags behind it by up to lag_slow,
    # slower beyond, at rest from lag_stop (m): an arm held back by the QP is not left behind by
    # a command running on to the goal, which would pull it straight at what holds it
    lag_slow: Pos = 0.02
    lag_stop: Pos = 0.05


class QPConfig(StrictModel):
    """Safety QP (ProxSuite dense) and its barrier constraints."""

    task_weight: Annotated[float, Field(ge=0)] = 100.0  # H = M + w J^T Lambda J (see safety_qp)
    eps_abs: Pos = 1e-8
    eps_primal_infeasible: Pos = 1e-9  # ProxSuite's 1e-4 default misreports tight feasible QPs
    max_iter: Annotated[int, Field(ge=1)] = 20  # outer (ALM) iterations: the time budget
    max_iter_inner: Annotated[int, Field(ge=1)] = 20
    influence_distance: Pos = 0.15  # m: pairs farther apart do not enter the QP
    max_distance_rows: Annotated[int, Field(ge=1)] = 16
    # the closest capsules per obstacle (None: every capsule). A capsule left out moves with no
    # barrier and can be inside the margin when it comes back in.
    max_pairs_per_obstacle: Annotated[int, Field(ge=1)] | None = None
    barrier_k1: Pos = 40.0  # 1/s   (d'' + k1 d' + k2 (d - d_safe) >= 0)
    barrier_k2: Pos = 400.0  # 1/s^2
    barrier_buffer: Annotated[float, Field(ge=0)] = 0.003  # m added to the safety margin
    # world z of the table top the robot stands on (None: no table); the links keep
    # table_margin above it (controller.constraints.TableClearance)
    table_height: float | None = 0.0
    table_margin: Annotated[float, Field(ge=0)] = 0.01  # m
    # a link nears the table no faster than it stops above the margin braking at this
    # deceleration after this delay (the torque window's ramp); 0: no such bound
    # (controller.constraints.TableClearance)
    table_brake_deceleration: Annotated[float, Field(ge=0)] = 2.0  # m/s^2
    table_brake_delay: Annotated[float, Field(ge=0)] = 0.05  # s
    joint_limit_margin: Annotated[float, Field(ge=0)] = 0.05  # rad kept from the URDF limits
    joint_limit_k1: Pos = 40.0
    joint_limit_k2: Pos = 400.0
    velocity_margin: Annotated[float, Field(gt=0, le=1)] = 0.9  # fraction of the limit used
    velocity_gain: Pos = 50.0  # 1/s: ddq <= gain * (dq_max - dq)
    brake_damping: Pos = 20.0  # 1/s: braking fallback ddq = -brake_damping * dq


class RobotConfig(StrictModel):
    """Everything about the arm the controller needs, beside its URDF (`description`)."""

    # whose URDF and collision meshes (controller.robot_description): panda or fr3
    description: Literal["panda", "fr3"] = "panda"
    joint_names: tuple[str, ...]
    finger_joints: tuple[str, ...] = ("panda_finger_joint1", "panda_finger_joint2")
    finger_opening: Annotated[float, Field(ge=0, le=0.04)] = 0.04  # m, fingers locked here
    tcp_frame: str = "panda_hand_tcp"
    position_min: Vec7
    position_max: Vec7
    velocity_limit: tuple[Pos, Pos, Pos, Pos, Pos, Pos, Pos]
    torque_limit: tuple[Pos, Pos, Pos, Pos, Pos, Pos, Pos]
    torque_rate_limit: Pos = 1000.0  # Nm/s
    # kg m^2 per joint: the motors' inertia reflected through the gears, which a URDF leaves out
    # (added to the mass matrix's diagonal, in the controller's model and the MuJoCo scene)
    armature: tuple[float, float, float, float, float, float, float] = (0.0,) * 7
    control_period: Pos = 0.001  # s
    impedance: ImpedanceGains = ImpedanceGains()
    timing: TimingLimits = TimingLimits()
    qp: QPConfig = QPConfig()
    capsules: tuple[Capsule, ...] = Field(min_length=1)

    @field_validator("joint_names")
    @classmethod
    def _seven(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        if len(v) != 7:
            raise ValueError("the arm has 7 joints")
        return v

    @model_validator(mode="after")
    def _ordered(self) -> RobotConfig:
        for i, (lo, hi) in enumerate(zip(self.position_min, self.position_max, strict=True)):
            if not lo < hi:
                raise ValueError(f"position_min[{i}] must be below position_max[{i}]")
        for i, a in enumerate(self.armature):
            if not (a >= 0.0 and a < float("inf")):
                raise ValueError(f"armature[{i}] must be a non-negative number (got {a})")
        return self


DEFAULT_ROBOT = CONFIG_DIR / "robots" / "panda.yaml"


def load_robot_config(path: Path | str | None = None) -> RobotConfig:
    """Load a robot file (`configs/robots/*.yaml`; None: the Panda's)."""
    return load_config(path or DEFAULT_ROBOT, RobotConfig)
