"""What a run follows: the scenario's motion planned before the first cycle (start
configuration, first path, goal, re-planner), and the changes of path it scripts during the run
(a path replaced at a set time; a repeated skill's next leg)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.run_checks import start_overlap_problem
from controller.controller import CartesianController, StepInfo
from controller.dynamics import RobotDynamics
from controller.ik import solve_ik
from controller.pose_path import PosePath
from controller.quaternion import quat_angle, quat_to_matrix
from controller.robot_config import RobotConfig
from controller.robot_model import RobotModel
from geometry.spheres import Spheres
from model.config_io import ConfigError
from replanning.replan_loop import AsyncReplans, LockstepReplans
from replanning.replanner import Replanner, ReplanSettings
from sim.scenario import GeodesicPath, Scenario


def solve_start(
    cfg: RobotConfig, panda: RobotModel, pose: np.ndarray, seed: np.ndarray | None = None
) -> np.ndarray:
    """Joint configuration of a TCP start pose, by IK from `seed` (default: the posture)."""
    return solve_ik(
        panda,
        pose[:3],
        quat_to_matrix(pose[3:]),
        np.array(cfg.impedance.posture) if seed is None else seed,
        np.array(cfg.position_min),
        np.array(cfg.position_max),
    )


@dataclass
class Motion:
    """What the loop follows: the start configuration, the first path, the goal pose and, for a
    geodesic path with its obstacle metric, the re-planner and how often it runs (steps)."""

    q0: np.ndarray
    path: PosePath
    goal: np.ndarray
    replanner: Replanner | None = None
    replan_steps: int = 0
    start_pose: np.ndarray | None = None  # the TCP pose of q0 (a repeated skill returns there)


def plan_motion(
    sc: Scenario, cfg: RobotConfig, panda: RobotModel, obstacles: Spheres, source: str
) -> Motion:
    """The scenario's motion around `obstacles` (those at its start). Waypoints: joined by
    straight lines and slerp from the start. A geodesic: planned on the skill's shipped model
    from path.start (or, without the obstacle metric, the straight pose interpolation from the
    same start to the same goal). ConfigError (naming `source`) when a sphere is already within
    the safety margin of a link at the start configuration: such a run cannot start safely."""
    motion = _motion(sc, cfg, panda, obstacles, source)
    if (why := start_overlap_problem(cfg, motion.q0, obstacles, sc.safety_margin)) is not None:
        raise ConfigError(f"{source}: {why}")
    return motion


def _motion(
    sc: Scenario, cfg: RobotConfig, panda: RobotModel, obstacles: Spheres, source: str
) -> Motion:
    if not isinstance(sc.path, GeodesicPath):
        assert sc.start is not None
        if sc.start.joint is not None:
            q0 = np.array(sc.start.joint, dtype=float)
        else:
            q0 = solve_start(cfg, panda, np.array(sc.start.pose))
        start_pose = tcp_pose(panda, q0)
        poses = np.array(sc.path.poses, dtype=float)
        if (
            np.linalg.norm(poses[0, :3] - start_pose[:3]) > 1e-3
            or quat_angle(poses[0, 3:], start_pose[3:]) > 1e-3
        ):
            poses = np.vstack([start_pose, poses])
        return Motion(q0, PosePath.from_waypoints(poses, cfg.timing), poses[-1])
    from app.geodesic_setup import skill_planner

    sp = skill_planner(sc, source)
    q0 = solve_start(cfg, panda, sp.start, sp.ik_seed)  # the start IK of the skill's demos
    start_pose = tcp_pose(panda, q0)
    if not sc.path.obstacle_metric:
        path = PosePath.from_waypoints(np.array([start_pose, sp.goal]), cfg.timing)
        return Motion(q0, path, sp.goal)
    g = sc.path
    settings = ReplanSettings(eta=g.eta, inflate=g.inflate, clearance=g.clearance,
                              keep_clear=g.keep_clear, plan_speed=g.plan_speed,
                              horizon=g.horizon, refine_first=g.refine_first)  # fmt: skip
    replanner = Replanner(sp.planner, sp.goal, cfg.timing, settings)
    path = replanner.first_path(start_pose, obstacles)
    steps = max(1, round(g.replan_period / cfg.control_period))
    return Motion(q0, path, sp.goal, replanner, steps, start_pose)


def tcp_pose(panda: RobotModel, q: np.ndarray) -> np.ndarray:
    """The TCP pose (position, (w,x,y,z) quaternion) at joint configuration q."""
    dyn = RobotDynamics(panda)
    dyn.update(q, np.zeros(7))
    return dyn.tcp_pose


def with_speed(cfg: RobotConfig, sc: Scenario) -> RobotConfig:
    """The robot's timing with the scenario's lower TCP speed limit, if it sets one."""
    if sc.max_linear_velocity is None or sc.max_linear_velocity >= cfg.timing.max_linear_velocity:
        return cfg
    timing = cfg.timing.model_copy(update={"max_linear_velocity": sc.max_linear_velocity})
    return cfg.model_copy(update={"timing": timing})


class MotionEvents:
    """The scenario's changes of path during a run, besides the re-planner's: `replace_path`
    switched in at its time, and, for a repeated skill, the next leg (back to the start, then
    to the goal again, ...) asked for as soon as one ends. `goal` is the pose the run is
    judged against."""

    def __init__(self, sc: Scenario, cfg: RobotConfig, motion: Motion) -> None:
        self.sc, self.cfg = sc, cfg
        self.goal = motion.goal
        self.legs = [motion.goal, motion.start_pose]  # leg k goes to legs[k % 2]
        self._replaced = sc.replace_path is None

    def before(self, t: float, ctrl: CartesianController) -> None:
        if not self._replaced and t >= self.sc.replace_path.at:
            rp = self.sc.replace_path
            ctrl.set_path(PosePath.from_waypoints(np.array(rp.poses), self.cfg.timing))
            self.goal = np.array(rp.poses[-1])
            self._replaced = True

    def after(self, i: int, info: StepInfo, ctrl: CartesianController,
              replans: LockstepReplans | AsyncReplans | None,
              seen: Spheres) -> None:  # fmt: skip
        if self.sc.repeat and info.path_done and replans is not None:
            replans.leg(i, ctrl, self.legs[(replans.legs + 1) % 2], seen)

    def final_goal(self, replans: LockstepReplans | AsyncReplans | None) -> np.ndarray:
        """The goal of the leg the run ended on."""
        if self.sc.repeat and replans is not None:
            return self.legs[replans.legs % 2]
        return self.goal
