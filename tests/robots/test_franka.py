"""The controller drives an FR3 through franky and the real libfranka protocol, against
franky-sim's MuJoCo server on loopback (started here, in real time): a TCP motion with the
controller's torques, the robot adding gravity, ends at its goal within the joint limits and
stops cleanly; a server that dies mid-motion ends the run with a clear message, not a hang."""

from __future__ import annotations

import time

import numpy as np
import pytest

from controller.controller import CartesianController
from controller.pose_path import PosePath
from controller.robot_config import RobotConfig, load_robot_config
from controller.robot_model import build_robot_model
from geometry.spheres import Spheres
from model.config_io import CONFIG_DIR
from robots.franka import FrankaRobot, RobotError

# the server steps its arm in real time, and libfranka expects an answer every millisecond:
# these tests run alone (make test), not beside others on the same two cores
pytestmark = pytest.mark.realtime


@pytest.fixture(scope="module")
def fr3() -> RobotConfig:
    return load_robot_config(CONFIG_DIR / "robots" / "fr3.yaml")


def connect(host: str, cfg: RobotConfig) -> FrankaRobot:
    return FrankaRobot(host, build_robot_model(cfg), cfg.torque_rate_limit * cfg.control_period,
                       realtime=False)  # fmt: skip


def follow(robot: FrankaRobot, ctrl: CartesianController, seconds: float) -> dict:
    """The control loop on the robot's own clock: one step per state it sends."""
    q_log, steps, t_end = [], 0, time.monotonic() + seconds
    while time.monotonic() < t_end:
        robot.wait_for_cycle()
        q, dq = robot.read_joint_state()
        info = ctrl.step(q, dq, Spheres.empty())
        robot.write_torque(info.tau)
        q_log.append(q)
        steps += 1
    return {"q": np.array(q_log), "steps": steps, "fallbacks": ctrl.counters.qp_fallbacks}


def test_a_tcp_motion_over_libfranka_reaches_its_goal(server, fr3):
    _, host = server
    robot = connect(host, fr3)
    robot.move_to(np.array(fr3.impedance.posture), speed=0.3)
    model = robot.model
    ctrl = CartesianController(fr3, model, safety_margin=0.03)
    q, dq = robot.read_joint_state()
    ctrl.dyn.update(q, dq)
    start = ctrl.dyn.tcp_pose
    goal = start + np.r_[0.06, -0.05, -0.04, np.zeros(4)]
    ctrl.set_path(PosePath.from_waypoints(np.stack([start, goal]), fr3.timing))
    robot.start_torque()
    run = follow(robot, ctrl, 3.0)
    why = robot.stop()
    q_end, _ = robot.read_joint_state()
    ctrl.dyn.update(q_end, np.zeros(7))
    err = np.linalg.norm(ctrl.dyn.tcp_position - goal[:3])
    lo, hi = np.array(fr3.position_min), np.array(fr3.position_max)
    print(f"\n{run['steps']} steps in 3 s over libfranka; goal error {1e3 * err:.1f} mm")
    assert why is None  # a clean stop
    assert run["steps"] > 1000  # a step for most of the robot's 3,000 cycles
    assert err < 0.005 and run["fallbacks"] == 0
    assert np.all(run["q"] > lo) and np.all(run["q"] < hi)


def test_a_server_that_dies_mid_motion_ends_the_run_with_a_message(server, fr3):
    proc, host = server
    robot = connect(host, fr3)
    ctrl = CartesianController(fr3, robot.model, safety_margin=0.03)
    q, dq = robot.read_joint_state()
    ctrl.dyn.update(q, dq)
    here = ctrl.dyn.tcp_pose
    there = here + np.r_[0.0, 0.0, -0.02, np.zeros(4)]
    ctrl.set_path(PosePath.from_waypoints(np.stack([here, there]), fr3.timing))
    robot.start_torque()
    follow(robot, ctrl, 0.5)
    proc.kill()
    t_kill = time.monotonic()
    with pytest.raises(RobotError, match="connection is lost"):
        follow(robot, ctrl, 5.0)
    noticed = time.monotonic() - t_kill
    why = robot.stop()
    print(f"\nlost connection noticed after {1e3 * noticed:.0f} ms; stop: {why}")
    assert noticed < 1.0
    assert why is not None and "robot at" in why


def test_a_motion_the_robot_ends_is_noticed(server, fr3):
    """No torque within the signal timeout: libfranka's watchdog ends the motion, and the
    adapter says so, with the robot's reason (the loop looks every few cycles)."""
    _, host = server
    robot = connect(host, fr3)
    robot.start_torque()
    robot.check_motion()  # running
    time.sleep(0.2)  # no torque sent: past the 50 ms watchdog
    with pytest.raises(RobotError, match=r"ended the motion.*torque signal"):
        robot.check_motion()
    robot.stop()


def test_connecting_without_real_time_leaves_the_scheduler_as_it_was(server, fr3):
    """libfranka raises its caller to SCHED_FIFO where it may, even told to ignore real time;
    a loop left at FIFO is throttled by the kernel 50 ms every second, and so is every process
    it forks (this broke the real-time run that came after these tests)."""
    import os

    _, host = server
    before = os.sched_getscheduler(0)
    robot = connect(host, fr3)
    robot.start_torque()
    assert os.sched_getscheduler(0) == before
    robot.stop()
