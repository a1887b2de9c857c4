"""The small interface between the controller and a robot (simulated or real)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class ObstacleState:
    """Spheres the controller must keep away from, in the world frame (arrays over obstacles)."""

    position: np.ndarray  # (K, 3) m
    velocity: np.ndarray  # (K, 3) m/s
    acceleration: np.ndarray  # (K, 3) m/s^2
    radius: np.ndarray  # (K,) m

    @staticmethod
    def empty() -> ObstacleState:
        z = np.zeros((0, 3))
        return ObstacleState(z, z.copy(), z.copy(), np.zeros(0))

    def __len__(self) -> int:
        return len(self.radius)


class RobotInterface(Protocol):
    """What the control loop needs from a robot: read q, dq; write torque. (Its clock, for a
    robot that keeps its own, is the loop's clock; obstacles come from a source of their own.)"""

    def read_joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (7,) rad and velocities (7,) rad/s."""
        ...

    def write_torque(self, tau: np.ndarray) -> None:
        """Send joint torques (7,) Nm, to be held until the next write."""
        ...
