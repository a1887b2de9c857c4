"""Gravity compensation from Pinocchio alone holds the MuJoCo arm still."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import build_scene


def test_gravity_compensation_holds_the_arm(robot_cfg, panda):
    robot = MujocoPanda(build_scene(robot_cfg))
    data = panda.new_data()
    rng = np.random.default_rng(3)
    lo, hi = np.array(robot_cfg.position_min) + 0.3, np.array(robot_cfg.position_max) - 0.3
    worst = 0.0
    for q0 in [np.array(robot_cfg.impedance.posture), *rng.uniform(lo, hi, size=(2, 7))]:
        robot.set_joint_state(q0)
        p0 = robot.tcp_pose()[:3]
        for _ in range(2000):  # 2 s at 1 kHz
            q, _ = robot.read_joint_state()
            robot.write_torque(pin.computeGeneralizedGravity(panda.model, data, q))
            robot.step()
        p1 = robot.tcp_pose()[:3]
        worst = max(worst, float(np.linalg.norm(p1 - p0)))
    print(f"\nworst TCP drift in 2 s under gravity compensation: {worst:.2e} m")
    assert worst < 1e-3


def test_without_compensation_the_arm_falls(robot_cfg):
    """The check above can fail: with zero torque the TCP moves far in 2 s."""
    robot = MujocoPanda(build_scene(robot_cfg))
    robot.set_joint_state(np.array(robot_cfg.impedance.posture))
    p0 = robot.tcp_pose()[:3]
    for _ in range(2000):
        robot.write_torque(np.zeros(7))
        robot.step()
    p1 = robot.tcp_pose()[:3]
    assert np.linalg.norm(p1 - p0) > 0.05
