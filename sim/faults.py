"""Fault injection (a scenario's `faults:` list): what can go wrong around the control loop, made
to happen on purpose, and what the loop did about it (summary.json's `faults`).

- planner_killed: the planner process gets SIGKILL at `at` (lock-step: the in-process re-planner
  stops answering). The loop keeps the last path and brakes to rest along it.
- planner_delay: from `at` on, every re-plan answers `delay` s late. The loop keeps tracking the
  path it has; an answer whose join pose the command has passed is dropped (late).
- obstacle_appears: obstacle `obstacle` is out of reach (far away) until `at`, then is where its
  motion puts it, with no warning: the safety QP keeps the margin, the planner re-plans.
- qp_infeasible: from `at` for `duration` s the safety QP gets contradictory rows; each step
  falls back to braking (damping within the torque window).
- sensor_noise: Gaussian noise on the joint positions and velocities the controller reads.
- obstacle_nan: obstacle `obstacle`'s perceived position is NaN from `at` for `duration` s; the
  obstacle feed rejects it and keeps its last valid state (controller.obstacle_feed).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from geometry.spheres import Spheres
from model.config_io import StrictModel
from sim.obstacle_motion import ObstacleTrack

NonNeg = Annotated[float, Field(ge=0)]
Span = Annotated[float, Field(gt=0, le=600)]
HIDDEN = np.array([10.0, 10.0, 10.0])  # m: where an obstacle waits before it appears


class PlannerKilled(StrictModel):
    type: Literal["planner_killed"]
    at: NonNeg


class PlannerDelay(StrictModel):
    type: Literal["planner_delay"]
    at: NonNeg = 0.0
    delay: Annotated[float, Field(gt=0, le=10)] = 0.2


class ObstacleAppears(StrictModel):
    type: Literal["obstacle_appears"]
    obstacle: Annotated[int, Field(ge=0)] = 0
    at: Span


class QPInfeasible(StrictModel):
    type: Literal["qp_infeasible"]
    at: NonNeg
    duration: Span = 0.1


class SensorNoise(StrictModel):
    type: Literal["sensor_noise"]
    position_sigma: Annotated[float, Field(ge=0, le=0.1)] = 1e-4  # rad
    velocity_sigma: Annotated[float, Field(ge=0, le=1.0)] = 1e-3  # rad/s


class ObstacleNaN(StrictModel):
    type: Literal["obstacle_nan"]
    obstacle: Annotated[int, Field(ge=0)] = 0
    at: NonNeg
    duration: Span = 0.05


Fault = Annotated[
    PlannerKilled | PlannerDelay | ObstacleAppears | QPInfeasible | SensorNoise | ObstacleNaN,
    Field(discriminator="type"),
]


def _window(at: float, duration: float, dt: float) -> range:
    return range(round(at / dt), round((at + duration) / dt))


class FaultInjector:
    """The faults of one run, turned into per-step decisions for the loop (deterministic for a
    seed). Reports what was injected and how it was handled (`report`)."""

    def __init__(self, faults: tuple[Any, ...], dt: float, seed: int = 0) -> None:
        self.faults, self.dt = faults, dt
        self._rng = np.random.default_rng(seed + 7919)
        kinds = {type(f): f for f in faults}
        killed, delay = kinds.get(PlannerKilled), kinds.get(PlannerDelay)
        self.kill_step = None if killed is None else round(killed.at / dt)
        self._delay = None if delay is None else (round(delay.at / dt), delay.delay)
        self.noise = kinds.get(SensorNoise)
        self._qp = set().union(*(_window(f.at, f.duration, dt) for f in faults
                                 if isinstance(f, QPInfeasible)))  # fmt: skip
        self._nan: dict[int, list[int]] = {}
        for f in faults:
            if isinstance(f, ObstacleNaN):
                for i in _window(f.at, f.duration, dt):
                    self._nan.setdefault(i, []).append(f.obstacle)
        self.qp_steps = self.nan_steps = 0  # the steps at which these faults were injected

    def __bool__(self) -> bool:
        return bool(self.faults)

    def hide_until_they_appear(self, track: ObstacleTrack) -> None:
        """Put each appearing obstacle far away, at rest, before its `at` (in place)."""
        for f in self.faults:
            if isinstance(f, ObstacleAppears):
                i = min(round(f.at / self.dt), len(track.position))
                track.position[:i, f.obstacle] = HIDDEN
                track.velocity[:i, f.obstacle] = 0.0
                track.acceleration[:i, f.obstacle] = 0.0

    def planner_delay(self, i: int) -> float:
        """Seconds by which a re-plan asked for at step i answers late (0: on time)."""
        return self._delay[1] if self._delay is not None and i >= self._delay[0] else 0.0

    def qp_infeasible(self, i: int) -> bool:
        hit = i in self._qp
        self.qp_steps += hit
        return hit

    def joint_state(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint state as the controller reads it (with the sensor noise, if injected)."""
        if self.noise is None:
            return q, dq
        n = self.noise
        return (q + self._rng.normal(0.0, n.position_sigma, q.shape),
                dq + self._rng.normal(0.0, n.velocity_sigma, dq.shape))  # fmt: skip

    def obstacle_feed(self, i: int, obs: Spheres) -> Spheres:
        """The obstacles as perceived at step i (NaN positions where injected)."""
        bad = self._nan.get(i)
        if not bad:
            return obs
        self.nan_steps += 1
        position = obs.position.copy()
        position[bad] = np.nan
        return Spheres(position, obs.velocity, obs.acceleration, obs.radius)

    def report(self, handled: dict[int, tuple[bool, str]]) -> dict[str, Any]:
        """summary.json's `faults`: each injected fault with whether and how it was handled
        (`handled`: by the fault's index, from the run)."""
        injected = []
        for k, f in enumerate(self.faults):
            ok, how = handled.get(k, (False, "no handling recorded"))
            injected.append({**f.model_dump(), "handled": ok, "how": how})
        return {"injected": injected, "handled": sum(f["handled"] for f in injected)}
