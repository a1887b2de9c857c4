"""An obstacle pressing down on the wrist of an arm stretched low over the table (the squeeze
bench/soak.py met at 583 s): with the table barrier the QP moves the arm sideways and keeps both
its clearance and the table; without it, it pushes the wrist into the table and is overrun."""

from __future__ import annotations

import numpy as np
import pytest

from controller.controller import CartesianController
from controller.pose_path import PosePath
from controller.quaternion import matrix_to_quat
from geometry.spheres import Spheres
from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import build_scene
from tests.sim.closed_loop import run_loop

Q0 = np.array([0.9936, 1.68, -1.3022, -1.774, 1.4024, 0.1422, -2.7327])
RADIUS, MARGIN = 0.035, 0.03
# the soak's obstacle 0 over those 1.4 s, its track extended one second back
P1, P2 = np.array([0.4972, 0.0151, 0.2766]), np.array([0.5137, -0.0201, 0.2422])
VELOCITY = (P2 - P1) / 1.4
START = P1 - VELOCITY


def _squeeze(robot_cfg, panda, table: bool, steps: int = 4000) -> dict[str, float]:
    cfg = robot_cfg
    if not table:
        cfg = cfg.model_copy(update={"qp": cfg.qp.model_copy(update={"table_height": None})})
    scene = build_scene(cfg, [RADIUS])
    robot = MujocoPanda(scene)
    robot.set_joint_state(Q0)
    ctrl = CartesianController(cfg, panda, MARGIN)
    ctrl.dyn.update(Q0, np.zeros(7))
    pose = np.concatenate([ctrl.dyn.tcp_position, matrix_to_quat(ctrl.dyn.tcp_rotation[None])[0]])
    above = pose + np.array([0, 0, 0.01, 0, 0, 0, 0])  # the command: hold, 1 cm higher
    ctrl.set_path(PosePath.from_waypoints(np.array([pose, above]), cfg.timing))
    run = run_loop(ctrl, robot, scene.table_geom_id, steps, lambda i: Spheres(
        (START + VELOCITY * i * cfg.control_period)[None], VELOCITY[None], np.zeros((1, 3)),
        np.array([RADIUS])))  # fmt: skip
    return {"clearance": run.clearance, "table_contacts": run.table_contacts,
            "fallbacks": run.fallbacks}  # fmt: skip


@pytest.fixture(scope="module")
def runs(robot_cfg, panda):
    return {t: _squeeze(robot_cfg, panda, t) for t in (True, False)}


def test_with_the_table_barrier_the_arm_keeps_its_margin_and_off_the_table(runs):
    on = runs[True]
    print(f"\nwith the table barrier: {on}; without: {runs[False]}")
    assert on["table_contacts"] == 0 and on["fallbacks"] == 0
    assert on["clearance"] >= MARGIN - 0.002


def test_without_it_the_wrist_is_pinned_on_the_table_and_overrun(runs):
    off = runs[False]
    assert off["table_contacts"] > 0
    assert off["clearance"] < MARGIN - 0.002
