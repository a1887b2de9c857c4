"""A hand that dives at the table (campaign grasp seed 4, run 43, tests/data/table_dive/): a
sphere circling at 0.22 m/s, within the guaranteed speed, pushes the arm away from it and down
while the command pulls the hand down too; the second-order table barrier let the hand near
the table at 1 m/s from 8 cm, where the torque-rate limit could not stop it, and the relaxed QP
let it in. Restarted from the logged state 0.4 s before, with the logged spheres and the
command held where it was: with the braking bound of the table rows (a link nears the table no
faster than it can stop above the margin) no link touches the table; without it (deceleration
0) the hand does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from controller.controller import CartesianController
from controller.pose_path import PosePath
from geometry.spheres import Spheres
from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import build_scene
from tests.sim.closed_loop import run_loop

STATE = Path(__file__).parents[1] / "data" / "table_dive" / "grasp_s4_r0043.npz"
MARGIN = 0.03  # the scenario's safety margin


def _dive(robot_cfg, panda, deceleration: float) -> tuple[int, float]:
    """(table contacts, the smallest table clearance the controller saw) of the restart."""
    cfg = robot_cfg.model_copy(update={"qp": robot_cfg.qp.model_copy(
        update={"table_brake_deceleration": deceleration})})  # fmt: skip
    s = np.load(STATE)
    position, radius = s["obstacle_position"], s["obstacle_radius"]
    velocity = np.gradient(position, cfg.control_period, axis=0)
    scene = build_scene(cfg, list(radius))
    robot = MujocoPanda(scene)
    robot.set_joint_state(s["q"], s["dq"])
    ctrl = CartesianController(cfg, panda, MARGIN)
    ctrl.tau_prev = s["tau_prev"].copy()
    hold = s["command"]
    ctrl.set_path(PosePath.from_waypoints(np.array([hold, hold + [0, 0, 5e-4, 0, 0, 0, 0]]),
                                          cfg.timing))  # fmt: skip
    run = run_loop(ctrl, robot, scene.table_geom_id, len(position) - 1, lambda i: Spheres(
        position[i], velocity[i], np.zeros_like(position[i]), radius))  # fmt: skip
    return run.table_contacts, run.table_clearance


@pytest.fixture(scope="module")
def dives(robot_cfg, panda):
    return {a: _dive(robot_cfg, panda, a) for a in (robot_cfg.qp.table_brake_deceleration, 0.0)}


def test_with_the_braking_bound_no_link_touches_the_table(dives, robot_cfg):
    contacts, lowest = dives[robot_cfg.qp.table_brake_deceleration]
    assert contacts == 0 and lowest >= robot_cfg.qp.table_margin, (contacts, lowest)


def test_without_it_the_hand_dives_into_the_table(dives):
    contacts, lowest = dives[0.0]
    assert contacts > 0 and lowest < 0.0, (contacts, lowest)
