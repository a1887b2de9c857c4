"""Scripted obstacle motion: position, velocity and acceleration of each sphere at time t.

Each motion evaluates whole arrays of times at once (`along`); a run evaluates its obstacles'
states at all of its control steps before the loop starts (`ScriptedObstacles.track`): one
state a step cost 60 us inside the 1 kHz loop, a lookup costs nothing.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, model_validator

from geometry.spheres import Spheres
from model.config_io import StrictModel

Vec3 = tuple[float, float, float]
Triple = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]


class StaticMotion(StrictModel):
    type: Literal["static"]
    position: Vec3

    def along(self, t: np.ndarray) -> Triple:
        z = np.zeros((len(t), 3))
        return np.tile(np.array(self.position), (len(t), 1)), z, z.copy()


class LinearMotion(StrictModel):
    """From `start` to `end` during [t_start, t_end] along a straight line, at rest outside it.

    The timing along the line is the quintic smoothstep, so velocity and acceleration are
    continuous (the safety QP uses the obstacle's acceleration).
    """

    type: Literal["linear"]
    start: Vec3
    end: Vec3
    t_start: NonNeg
    t_end: Pos

    @model_validator(mode="after")
    def _ordered(self) -> LinearMotion:
        if not self.t_end > self.t_start:
            raise ValueError(f"t_end ({self.t_end}) must be after t_start ({self.t_start})")
        return self

    def along(self, t: np.ndarray) -> Triple:
        a, b = np.array(self.start), np.array(self.end)
        T = max(self.t_end - self.t_start, 1e-9)
        u = np.clip((t - self.t_start) / T, 0.0, 1.0)
        inside = (u > 0.0) & (u < 1.0)
        s = u**3 * (10 - 15 * u + 6 * u**2)
        ds = np.where(inside, 30 * u**2 * (1 - u) ** 2 / T, 0.0)
        dds = np.where(inside, 60 * u * (1 - u) * (1 - 2 * u) / T**2, 0.0)
        d = b - a
        return a + s[:, None] * d, ds[:, None] * d, dds[:, None] * d


class CircleMotion(StrictModel):
    """Uniform motion on a circle of `radius` about `center`, in the plane normal to `axis`."""

    type: Literal["circle"]
    center: Vec3
    radius: Pos
    period: Pos
    axis: Vec3 = (0.0, 0.0, 1.0)
    phase: float = 0.0  # rad

    @model_validator(mode="after")
    def _axis(self) -> CircleMotion:
        if not np.linalg.norm(self.axis) > 1e-9:
            raise ValueError("axis: must not be the zero vector")
        return self

    def along(self, t: np.ndarray) -> Triple:
        n = np.array(self.axis) / max(np.linalg.norm(self.axis), 1e-12)
        helper = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(n, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        w = 2 * np.pi / self.period
        th = (w * t + self.phase)[:, None]
        radial = np.cos(th) * e1 + np.sin(th) * e2
        tangent = -np.sin(th) * e1 + np.cos(th) * e2
        c = np.array(self.center)
        return c + self.radius * radial, self.radius * w * tangent, -self.radius * w**2 * radial


class OscillateMotion(StrictModel):
    """center + amplitude * sin(2 pi t / period + phase), per axis."""

    type: Literal["oscillate"]
    center: Vec3
    amplitude: Vec3
    period: Pos
    phase: float = 0.0

    def along(self, t: np.ndarray) -> Triple:
        w = 2 * np.pi / self.period
        amp = np.array(self.amplitude)
        th = (w * t + self.phase)[:, None]
        return (
            np.array(self.center) + amp * np.sin(th),
            amp * w * np.cos(th),
            -amp * w**2 * np.sin(th),
        )


class WanderMotion(StrictModel):
    """A smooth pseudo-random drift that never leaves the box center +- extent: per axis a sum of
    `terms` sinusoids with periods drawn from [period_min, period_max], random phases and
    weights summing to one (from `seed`). For long runs (bench/soak.py)."""

    type: Literal["wander"]
    center: Vec3
    extent: tuple[NonNeg, NonNeg, NonNeg]
    period_min: Pos = 3.0
    period_max: Pos = 10.0
    terms: Annotated[int, Field(ge=1, le=10)] = 3
    seed: Annotated[int, Field(ge=0)] = 0

    @model_validator(mode="after")
    def _periods(self) -> WanderMotion:
        if self.period_max < self.period_min:
            raise ValueError(f"period_max ({self.period_max}) must be at least period_min")
        return self

    def along(self, t: np.ndarray) -> Triple:
        rng = np.random.default_rng(self.seed)
        w = 2 * np.pi / rng.uniform(self.period_min, self.period_max, (self.terms, 3))
        phase = rng.uniform(0.0, 2 * np.pi, (self.terms, 3))
        weight = rng.uniform(0.5, 1.0, (self.terms, 3))
        amp = np.array(self.extent) * weight / weight.sum(axis=0)  # (terms, 3), sums to extent
        th = w[None] * np.asarray(t, dtype=float)[:, None, None] + phase[None]  # (T, terms, 3)
        return (
            np.array(self.center) + (amp * np.sin(th)).sum(axis=1),
            (amp * w * np.cos(th)).sum(axis=1),
            -(amp * w**2 * np.sin(th)).sum(axis=1),
        )


def motion_at(motion: StaticMotion | LinearMotion | CircleMotion | OscillateMotion | WanderMotion,
              t: float) -> Triple:  # fmt: skip
    """(position, velocity, acceleration), each (3,), of one motion at time t."""
    p, v, a = motion.along(np.array([float(t)]))
    return p[0], v[0], a[0]


Motion = Annotated[
    StaticMotion | LinearMotion | CircleMotion | OscillateMotion | WanderMotion,
    Field(discriminator="type"),
]


class ObstacleSpec(StrictModel):
    radius: Pos
    motion: Motion


class ScriptedObstacles:
    """All obstacles of a scenario, with a per-run time shift and position offset (from a seed)."""

    def __init__(
        self, specs: list[ObstacleSpec], time_shift: np.ndarray, offset: np.ndarray
    ) -> None:
        self.specs = specs
        self.time_shift = time_shift
        self.offset = offset
        k = len(specs)
        self.radius = np.array([s.radius for s in specs], dtype=float).reshape(k)

    def state(self, t: float) -> Spheres:
        return self.track(np.array([float(t)])).state(0)

    def track(self, times: np.ndarray) -> ObstacleTrack:
        """The states at all `times` (T,), computed at once."""
        times = np.asarray(times, dtype=float)
        k = len(self.specs)
        pos, vel, acc = (np.zeros((len(times), k, 3)) for _ in range(3))
        for i, spec in enumerate(self.specs):
            p, v, a = spec.motion.along(times - self.time_shift[i])
            pos[:, i], vel[:, i], acc[:, i] = p + self.offset[i], v, a
        return ObstacleTrack(pos, vel, acc, self.radius.copy())


class ObstacleTrack:
    """Obstacle states at a run's control steps: (T, K, 3) positions, velocities, accelerations."""

    def __init__(self, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                 radius: np.ndarray) -> None:  # fmt: skip
        self.position, self.velocity, self.acceleration = position, velocity, acceleration
        self.radius = radius

    def state(self, i: int) -> Spheres:
        """The state at step i (views into the track, not to be written; not flagged read-only
        either: the compiled kernels would be compiled again, inside the loop, for read-only
        arrays)."""
        return Spheres(self.position[i], self.velocity[i], self.acceleration[i],
                             self.radius)  # fmt: skip
