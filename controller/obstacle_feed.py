"""The obstacle feed's check: what the controller and the planner see of the obstacles.

A perceived obstacle whose position, velocity or acceleration is not finite, or whose radius is
not a positive finite number, is rejected and that obstacle's last valid state kept in its place
(counted), so that a NaN from a sensor never reaches the distance constraints or the planner's
metric. An obstacle that has never been valid is moved out of reach (far away, at rest).
"""

from __future__ import annotations

import numpy as np

from controller.interface import ObstacleState
from controller.kernels import valid_obstacles

FAR = 1e3  # m: where an obstacle with no valid state yet is put (outside any influence distance)


class ObstacleFeed:
    """Checks each step's ObstacleState; `rejected` counts the obstacle readings replaced."""

    def __init__(self) -> None:
        self._last: ObstacleState | None = None
        self.rejected = 0
        self.rejected_steps = 0

    def accept(self, obs: ObstacleState) -> ObstacleState:
        """`obs` itself when every obstacle is valid, else a copy with the invalid ones replaced
        by their last valid state."""
        if valid_obstacles(obs.position, obs.velocity, obs.acceleration, obs.radius):
            self._last = obs  # the common case, in one compiled call
            return obs
        ok = (
            np.isfinite(obs.position).all(axis=1)
            & np.isfinite(obs.velocity).all(axis=1)
            & np.isfinite(obs.acceleration).all(axis=1)
            & np.isfinite(obs.radius)
            & (obs.radius > 0)
        )
        bad = ~ok
        self.rejected += int(bad.sum())
        self.rejected_steps += 1
        out = ObstacleState(obs.position.copy(), obs.velocity.copy(),
                            obs.acceleration.copy(), obs.radius.copy())  # fmt: skip
        last = self._last
        if last is not None and len(last) == len(obs):
            out.position[bad], out.velocity[bad] = last.position[bad], last.velocity[bad]
            out.acceleration[bad], out.radius[bad] = last.acceleration[bad], last.radius[bad]
        else:
            out.position[bad], out.velocity[bad], out.acceleration[bad] = FAR, 0.0, 0.0
            out.radius[bad] = 1e-3
        self._last = out
        return out
