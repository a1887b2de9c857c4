"""Where a run's obstacles come from: a scenario's scripts, or a perception process's live feed.

Each cycle a source gives two views of the same spheres: where they are (what the simulated
world shows and the log records) and what the controller and the planner are given (checked by
`controller.obstacle_feed.ObstacleFeed`: a non-finite, stale or out-of-workspace reading is
replaced by the last valid one and counted)."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from controller.obstacle_feed import ObstacleFeed
from geometry.spheres import Spheres
from robots.live_obstacles import WORKSPACE, LiveObstacles
from sim.faults import FaultInjector
from sim.obstacle_motion import ObstacleTrack


class ObstacleSource(Protocol):
    feed: ObstacleFeed
    slots: int  # the spheres the log has room for

    def first(self) -> Spheres:
        """The obstacles the motion is planned around, before the first cycle."""
        ...

    def read(self, i: int, t: float) -> tuple[Spheres, Spheres]:
        """(where the obstacles are, what the controller is given) at cycle i, time t (s)."""
        ...

    def radius(self) -> np.ndarray:
        """The radii of the spheres (the last seen, for a live feed), for the log."""
        ...


class NoObstacles:
    """No obstacles at all (a demonstration recorded among the task's objects only)."""

    def __init__(self) -> None:
        self.feed = ObstacleFeed()
        self.slots = 0
        self._none = Spheres.empty()

    def first(self) -> Spheres:
        return self._none

    def read(self, i: int, t: float) -> tuple[Spheres, Spheres]:
        return self._none, self._none

    def radius(self) -> np.ndarray:
        return self._none.radius


class ScriptedSource:
    """A scenario's scripted spheres, every step's state computed before the run (`track`, at
    the control period dt), read at the cycle's time; a fault injector may corrupt what the
    controller is given (sim.faults: NaN readings)."""

    def __init__(self, track: ObstacleTrack, radius: np.ndarray, dt: float,
                 faults: FaultInjector | None = None) -> None:  # fmt: skip
        self.track, self.dt, self.faults = track, dt, faults
        self._radius = np.asarray(radius, dtype=float)
        self.feed = ObstacleFeed()
        self.slots = len(self._radius)
        self._last = len(track.position) - 1

    def first(self) -> Spheres:
        return self.track.state(0)

    def read(self, i: int, t: float) -> tuple[Spheres, Spheres]:
        # the step nearest t: i itself on a simulated clock (t = i dt), the robot's time on one
        obs = self.track.state(min(round(t / self.dt), self._last))
        faults = self.faults
        return obs, self.feed.accept(faults.obstacle_feed(i, obs) if faults else obs)

    def radius(self) -> np.ndarray:
        return self._radius


class PerceivedSource:
    """The spheres a perception process sends (robots.live_obstacles), as last received, checked
    against the workspace: the world and the controller see the same checked spheres."""

    def __init__(self, live: LiveObstacles) -> None:
        self.live = live
        self.feed = ObstacleFeed(WORKSPACE)
        self.slots = live.slots
        self._seen = Spheres.empty()

    def first(self) -> Spheres:
        self._seen = self.feed.accept(*self.live.read())
        return self._seen

    def read(self, i: int, t: float) -> tuple[Spheres, Spheres]:
        self._seen = self.feed.accept(*self.live.read())
        return self._seen, self._seen

    def radius(self) -> np.ndarray:
        return self._seen.radius
