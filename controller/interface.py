"""The small interface between the control loop and a robot (simulated or real)."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class RobotInterface(Protocol):
    """What the control loop needs from a robot: read q, dq; write torque. (Its clock, for a
    robot that keeps its own, is the loop's clock; obstacles come from a source of their own.)"""

    def read_joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (7,) rad and velocities (7,) rad/s."""
        ...

    def write_torque(self, tau: np.ndarray) -> None:
        """Send joint torques (7,) Nm, to be held until the next write."""
        ...
