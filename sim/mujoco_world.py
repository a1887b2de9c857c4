"""The simulated world around the MuJoCo Panda, as an observer of the control loop: it shows the
obstacles as the scene's spheres, steps the physics once the torque is written, counts the arm's
contacts with the obstacles and the table, and shows the run in a viewer where asked."""

from __future__ import annotations

import numpy as np

from controller.controller import StepInfo
from geometry.spheres import Spheres
from sim.mujoco_robot import MujocoPanda


class MujocoWorld:
    """The world of a run of n control steps; `obstacle_contact` and `table_contact` (n,) say
    at which steps an obstacle touched the arm and the arm touched the table."""

    def __init__(self, robot: MujocoPanda, n: int, viewer: bool = False) -> None:
        self.robot = robot
        self.obstacle_contact = np.zeros(n, dtype=bool)
        self.table_contact = np.zeros(n, dtype=bool)
        self.collisions = 0  # obstacle contacts begun (a new robot geom, obstacle pair)
        self.contact_steps = 0
        self.table_contacts = 0  # the arm's contacts with the table begun
        self._radius = np.zeros(0)
        self._contacts: set[tuple[int, int]] = set()
        self._on_table: set[tuple[int, int]] = set()
        self._table = np.array([robot.scene.table_geom_id])
        self._viewer = None
        if viewer:
            from sim.live_viewer import LiveViewer

            self._viewer = LiveViewer(robot.model, robot.data)

    def see(self, i: int, t: float, obstacles: Spheres) -> None:
        """Place the spheres where the obstacles are (resized when a feed's radii change)."""
        r = obstacles.radius
        if r is not self._radius:
            if not np.array_equal(r, self._radius):
                self.robot.set_obstacle_radii(r)
            self._radius = r
        self.robot.set_obstacles(obstacles)

    def stepped(self, i: int, q: np.ndarray, dq: np.ndarray, info: StepInfo) -> None:
        """One physics step on the torque just written; the contacts it leaves."""
        robot = self.robot
        robot.step()
        now = robot.robot_obstacle_contacts()
        self.collisions += len(now - self._contacts)
        self.contact_steps += bool(now)
        self.obstacle_contact[i] = bool(now)
        self._contacts = now
        on_table = robot.robot_world_contacts(self._table)
        self.table_contacts += len(on_table - self._on_table)
        self.table_contact[i] = bool(on_table)
        self._on_table = on_table
        if self._viewer is not None:
            self._viewer.step(i)

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
