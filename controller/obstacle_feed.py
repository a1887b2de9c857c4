"""The obstacle feed's check: what the controller and the planner see of the obstacles.

A perceived obstacle whose position, velocity or acceleration is not finite, or whose radius is
not a positive finite number, is rejected and that obstacle's last valid state kept in its place
(counted), so that a NaN from a sensor never reaches the distance constraints or the planner's
metric. So is, for a feed from outside (robots.live_obstacles), a reading whose centre lies
outside the `workspace` box, or that the caller marks `stale` (too old). An obstacle that has
never been valid is moved out of reach (far away, at rest).
"""

from __future__ import annotations

import numpy as np

from controller.kernels import valid_obstacles
from geometry.spheres import Spheres

FAR = 1e3  # m: where an obstacle with no valid state yet is put (outside any influence distance)


class ObstacleFeed:
    """Checks each step's Spheres; `rejected` counts the obstacle readings replaced, and
    `rejected_by` by why (non_finite, outside, stale)."""

    def __init__(self, workspace: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """workspace: (lower, upper) corners (3,) of the box obstacle centres must lie in (None:
        anywhere, as the simulation's scripts park unused spheres far away)."""
        self._last: Spheres | None = None
        self.workspace = workspace
        self.rejected = 0
        self.rejected_steps = 0
        self.rejected_by = {"non_finite": 0, "outside": 0, "stale": 0}

    def accept(self, obs: Spheres, stale: np.ndarray | None = None,
               seen: np.ndarray | None = None) -> Spheres:  # fmt: skip
        """`obs` itself when every obstacle is valid, else a copy with the invalid ones replaced
        by their last valid state. stale (K,) bool: readings too old to use; seen (K,) bool: the
        obstacles a feed has reported at all (the others wait far away, outside any workspace:
        not checked against it)."""
        fine = valid_obstacles(obs.position, obs.velocity, obs.acceleration, obs.radius)
        inside = None
        if self.workspace is not None:
            lo, hi = self.workspace
            inside = np.all((obs.position >= lo) & (obs.position <= hi), axis=1)
            if seen is not None:
                inside |= ~seen
        if fine and (inside is None or inside.all()) and (stale is None or not stale.any()):
            self._last = obs  # the common case, in one compiled call
            return obs
        finite = (
            np.isfinite(obs.position).all(axis=1)
            & np.isfinite(obs.velocity).all(axis=1)
            & np.isfinite(obs.acceleration).all(axis=1)
            & np.isfinite(obs.radius)
            & (obs.radius > 0)
        )
        bad = ~finite
        self.rejected_by["non_finite"] += int(bad.sum())
        if inside is not None:
            self.rejected_by["outside"] += int(np.count_nonzero(finite & ~inside))
            bad |= ~inside
        if stale is not None:
            self.rejected_by["stale"] += int(np.count_nonzero(~bad & stale))
            bad |= stale
        self.rejected += int(bad.sum())
        self.rejected_steps += 1
        out = Spheres(obs.position.copy(), obs.velocity.copy(),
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
