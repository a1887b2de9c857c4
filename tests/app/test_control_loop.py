"""The control loop with real parts: the MuJoCo Panda, the controller, a scenario's scripted
obstacles, on the lock-step and the wall clock (the robot's own clock: tests/robots)."""

from __future__ import annotations

import numpy as np
import pytest

from app.clocks import LockstepClock, WallClock
from app.control_loop import ControlLoop
from app.motion import plan_motion
from app.obstacle_sources import ScriptedSource
from app.run_log import RunLog
from controller.controller import CartesianController
from controller.robot_model import arm_links
from geometry.spheres import Spheres
from sim.mujoco_robot import MujocoPanda
from sim.mujoco_world import MujocoWorld
from sim.panda_scene import build_scene
from sim.scenario import load_scenario

N = 300


class StoppedClock(LockstepClock):
    """The lock-step clock, noting that it was stopped."""

    stopped = False

    def stop(self) -> str:
        self.stopped = True
        return ""


class FailsAt:
    """An observer whose sensor gives out at cycle `at`."""

    def __init__(self, at: int) -> None:
        self.at = at

    def see(self, i: int, t: float, obstacles: Spheres) -> None:
        if i == self.at:
            raise ValueError("the sensor gave out")

    def stepped(self, i, q, dq, info) -> None:
        pass


def make_loop(cfg, panda, clock=None, observers=(), n=N):
    sc = load_scenario("scripted_crossing_obstacle")
    dt = cfg.control_period
    scripted = sc.scripted_obstacles(0)
    obstacles = ScriptedSource(scripted.track(np.arange(n) * dt), scripted.radius, dt)
    motion = plan_motion(sc, cfg, panda, obstacles.first(), sc.name)
    robot = MujocoPanda(build_scene(cfg, scripted.radius.tolist()))
    robot.set_joint_state(motion.q0)
    ctrl = CartesianController(cfg, panda, sc.safety_margin)
    ctrl.dyn.update(motion.q0, np.zeros(7))
    ctrl.set_path(motion.path)
    world = MujocoWorld(robot, n)
    loop = ControlLoop(clock or LockstepClock(dt), robot, ctrl, obstacles, dt,
                       observers=(world, *observers), log=RunLog(n, obstacles.slots))  # fmt: skip
    return loop, world


def test_a_fault_in_a_cycle_stops_the_clock_and_ends_the_run_with_its_reason(robot_cfg, panda):
    clock = StoppedClock(robot_cfg.control_period)
    loop, _ = make_loop(robot_cfg, panda, clock, (FailsAt(120),))
    end = loop.run(N, stop_on_fault=True)
    assert end.cycles == 120
    assert end.stop_reason == "ValueError: the sensor gave out"
    assert clock.stopped
    assert np.all(loop.log["time"][120:] == 0.0) and loop.log["time"][119] > 0.0


def test_without_stop_on_fault_the_fault_is_raised_and_the_clock_still_stopped(robot_cfg, panda):
    clock = StoppedClock(robot_cfg.control_period)
    loop, _ = make_loop(robot_cfg, panda, clock, (FailsAt(5),))
    with pytest.raises(ValueError, match="sensor"):
        loop.run(N)
    assert clock.stopped


def test_a_whole_run_records_every_cycle_at_its_simulated_time(robot_cfg, panda):
    loop, world = make_loop(robot_cfg, panda)
    end = loop.run(N)
    assert end.cycles == N and end.stop_reason == ""
    np.testing.assert_array_equal(loop.log["time"], np.arange(N) * robot_cfg.control_period)
    assert np.all(np.isfinite(loop.log["tau"])) and np.any(loop.log["tau"] != 0.0)
    moved = np.linalg.norm(loop.log["tcp_pose"][-1, :3] - loop.log["tcp_pose"][0, :3])
    assert moved > 1e-3  # the arm followed its path
    assert world.collisions == 0


@pytest.mark.parametrize("dt", [0.001, 0.002, 0.0005])
def test_a_simulated_cycle_reads_the_scripted_step_of_its_own_index(dt):
    # the obstacles are looked up by time (a robot's clock); on a simulated one, time i * dt
    # must give step i itself, for runs of any length
    i = np.arange(2_000_000)
    np.testing.assert_array_equal(np.round(i * dt / dt).astype(int), i)


def test_a_robot_time_reads_the_nearest_scripted_step():
    dt, n = 0.001, 50
    track_position = np.arange(n, dtype=float)[:, None, None] * np.ones((1, 1, 3))
    from sim.obstacle_motion import ObstacleTrack

    z = np.zeros((n, 1, 3))
    src = ScriptedSource(ObstacleTrack(track_position, z, z, np.array([0.03])),
                            np.array([0.03]), dt)  # fmt: skip
    assert src.read(0, 0.0104)[0].position[0, 0] == 10.0
    assert src.read(0, 0.0106)[0].position[0, 0] == 11.0
    assert src.read(0, 99.0)[0].position[0, 0] == n - 1  # past the script: its last state


def test_the_wall_clock_never_starts_a_cycle_early(robot_cfg, panda):
    dt = robot_cfg.control_period
    clock = WallClock(dt, 200)
    loop, _ = make_loop(robot_cfg, panda, clock, n=200)
    loop.run(200)
    assert np.all(clock.cycle_start >= np.arange(200) * dt - 1e-9)  # (rounding of a difference)
    fig = clock.figures(200, loop.log["cycle_us"])
    assert fig["mode"] == "realtime" and fig["max_gap_ms"] > 0.0


def test_the_world_counts_a_sphere_on_a_link_as_a_contact(robot_cfg, panda):
    _, world = make_loop(robot_cfg, panda, n=20)
    robot = world.robot
    body = robot.scene.link_body_ids[arm_links(robot_cfg)[3]]
    centre = robot.data.xpos[body].copy()
    z = np.zeros((1, 3))
    world.see(0, 0.0, Spheres(centre[None], z, z, np.array([0.03])))
    robot.forward_kinematics()
    world.stepped(0, np.zeros(7), np.zeros(7), None)
    assert world.collisions >= 1 and world.obstacle_contact[0] and world.contact_steps == 1
