"""What tells the control loop when its next cycle begins, and at what time: simulated time
(lock-step), the wall clock, or the robot's own control cycle."""

from __future__ import annotations

import time
from typing import Any, Protocol

import numpy as np


class Clock(Protocol):
    """`start()` before the first cycle; `wait(i)` blocks until cycle i may begin and returns
    its time in s from the start (None: the run is over); `stop()` after the last cycle returns
    why the clock stopped by itself ("" if it did not)."""

    def start(self) -> None: ...

    def wait(self, i: int) -> float | None: ...

    def stop(self) -> str: ...

    def figures(self, count: int, cycle_us: np.ndarray) -> dict[str, Any]:
        """The clock's own figures of the run (summary.json's `control`)."""
        ...


class LockstepClock:
    """Simulated time: cycle i is at i x dt and begins as soon as the one before ends (a run is
    then deterministic and as fast as it computes)."""

    mode = "lockstep"

    def __init__(self, dt: float) -> None:
        self.dt = dt

    def start(self) -> None:
        pass

    def wait(self, i: int) -> float | None:
        return i * self.dt

    def stop(self) -> str:
        return ""

    def figures(self, count: int, cycle_us: np.ndarray) -> dict[str, Any]:
        return {}


class WallClock:
    """Cycle i begins at wall time start + i x dt (`pace`), the time it really began kept for
    the deadline figures. spin: busy-wait all the way (a loop with a core of its own)."""

    mode = "realtime"

    def __init__(self, dt: float, n: int, spin: bool = False) -> None:
        self.dt, self.spin = dt, spin
        self.cycle_start = np.zeros(n)
        self.cycle_start.fill(0.0)  # every page written now, not inside the loop
        self.wall0 = 0.0

    def start(self) -> None:
        self.wall0 = time.perf_counter()

    def wait(self, i: int) -> float | None:
        t = i * self.dt
        self.cycle_start[i] = pace(self.wall0, t, spin=self.spin)
        return t

    def stop(self) -> str:
        return ""

    def figures(self, count: int, cycle_us: np.ndarray) -> dict[str, Any]:
        return realtime_figures(self.cycle_start[:count], cycle_us[:count], self.dt)


class RobotClock:
    """The robot's control cycle: each cycle waits for the robot's next state, its time is the
    robot's own, and the run is over after `duration`. The clock runs while the robot streams
    torques (`start_torque` ... `stop`, which brakes it); every `check_every` cycles it asks
    whether the robot still runs the motion (robots.franka.FrankaRobot.check_motion raises if
    not)."""

    mode = "robot"

    def __init__(self, robot: Any, duration: float, check_every: int = 10) -> None:
        self.robot, self.duration, self.check_every = robot, duration, check_every
        self._t0 = 0.0

    def start(self) -> None:
        self.robot.start_torque()
        self._t0 = self.robot.time

    def wait(self, i: int) -> float | None:
        self.robot.wait_for_cycle()
        t = self.robot.time - self._t0
        if t >= self.duration:
            return None
        if i % self.check_every == 0:
            self.robot.check_motion()
        return t

    def stop(self) -> str:
        return self.robot.stop() or ""

    def figures(self, count: int, cycle_us: np.ndarray) -> dict[str, Any]:
        return {"cycles": count}


def pace(wall0: float, t: float, spin: bool = False) -> float:
    """Wait until wall-clock time wall0 + t; returns the time the cycle starts, relative to
    wall0. spin: busy-wait all the way, for a loop with a core of its own (a core that sleeps
    between cycles wakes up slow: measured here, the control step's median 450-500 us paced
    with sleeps against 280-350 us spinning); else sleep, then spin for the last 0.2 ms."""
    target = wall0 + t
    now = time.perf_counter()
    if not spin and target - now > 0.0003:
        time.sleep(target - now - 0.0002)
    while (now := time.perf_counter()) < target:
        pass
    return now - wall0


def realtime_figures(cycle_start: np.ndarray, cycle_us: np.ndarray, dt: float) -> dict[str, Any]:
    """Deadline figures of a paced run: cycles over one period, the largest gap between the
    starts of consecutive cycles, and how far behind the clock the loop ever ran."""
    gaps = np.diff(cycle_start) * 1e3
    late = (cycle_start - np.arange(len(cycle_start)) * dt) * 1e3
    return {
        "mode": "realtime",
        "cycle_us_p50": float(np.percentile(cycle_us, 50)),
        "cycle_us_p99": float(np.percentile(cycle_us, 99)),
        "cycle_us_max": float(cycle_us.max()),
        "cycle_overruns": int(np.count_nonzero(cycle_us > dt * 1e6)),
        "cycle_overrun_share": float(np.mean(cycle_us > dt * 1e6)),
        "max_gap_ms": float(gaps.max()) if len(gaps) else 0.0,
        "max_behind_ms": float(late.max()),
    }
