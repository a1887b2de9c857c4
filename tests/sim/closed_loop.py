"""The controller driving the simulated Panda step by step among scripted spheres, as the sim
tests of the table run it: what each run counts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controller.controller import CartesianController
from geometry.spheres import Spheres
from sim.mujoco_robot import MujocoPanda


@dataclass
class LoopRun:
    table_contacts: int  # contacts with the table that began during the run
    clearance: float  # m: the smallest link-sphere distance the controller saw
    table_clearance: float  # m: the smallest link-table distance it saw
    fallbacks: int


def run_loop(ctrl: CartesianController, robot: MujocoPanda, table_geom: int, steps: int,
             obstacles: Callable[[int], Spheres]) -> LoopRun:  # fmt: skip
    """`steps` control steps, the spheres at step i `obstacles(i)`, the torque written and the
    world stepped each time."""
    table = np.array([table_geom])
    contacts, touching = 0, set()
    clearance = lowest = np.inf
    for i in range(steps):
        obs = obstacles(i)
        robot.set_obstacles(obs)
        info = ctrl.step(*robot.read_joint_state(), obs)
        robot.write_torque(info.tau)
        robot.step()
        clearance = min(clearance, info.min_clearance)
        lowest = min(lowest, info.table_clearance)
        now = robot.robot_world_contacts(table)
        contacts += len(now - touching)
        touching = now
    return LoopRun(contacts, clearance, lowest, ctrl.counters.qp_fallbacks)
