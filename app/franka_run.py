"""Run one scenario on a Franka through franky (robots.franka): a real FR3, or franky-sim's.

The same motion as in simulation (app.motion.plan_motion: the start configuration, the first
path and, for a geodesic scenario, the re-planner in its own process) and the same loop
(app.control_loop.ControlLoop), on the robot's own clock (app.clocks.RobotClock): each cycle
waits for the robot's next state, steps the controller on it and the obstacles of that instant,
and sends the torque. A real arm cannot be placed: the run first asks (unless told yes), then
brings it from where it stands to the start configuration with libfranka's jerk-limited joint
motion. On Ctrl-C, a lost connection or any fault of the loop the motion stops (the robot brakes
and holds) and the run still returns its summary and log, up to the last cycle, with the reason.
Contacts are not observed on a robot: `collisions` is None. The obstacles are the scenario's
scripted spheres, or those a perception process sends (robots.live_obstacles), checked by the
controller's ObstacleFeed against WORKSPACE.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from app.clocks import RobotClock
from app.control_loop import ControlLoop
from app.motion import MotionEvents, plan_motion, with_speed
from app.obstacle_sources import PerceivedSource, ScriptedSource
from app.run_log import RunLog
from app.run_scenario import RunResult
from app.run_summary import goal_error, summarise
from controller.controller import CartesianController
from controller.robot_config import RobotConfig
from controller.robot_model import build_robot_model
from model.config_io import ConfigError
from replanning.replan_loop import AsyncReplans, rate_while_moving
from robots.franka import CYCLE, FrankaRobot, RobotError
from robots.live_obstacles import LiveObstacles
from sim.scenario import Scenario

START_SPEED = 0.1  # of libfranka's top joint dynamics, for the move to the start
CHECK_EVERY = 10  # cycles between looks at whether the robot still runs the motion (13 us)


class NotConfirmedError(Exception):
    """The user did not allow the move to the start."""


def run_franka(
    sc: Scenario,
    cfg: RobotConfig,
    host: str,
    seed: int = 0,
    confirm: Callable[[str], bool] | None = None,
    realtime_kernel: bool = True,
    source: str | None = None,
    live: LiveObstacles | None = None,
) -> RunResult:
    """Run `sc` on the Franka at `host`. confirm(question): asked before the arm moves to the
    start (None: it moves). realtime_kernel: False on a kernel without real-time capabilities
    (franky-sim, a desktop). live: the obstacles from a perception feed instead of the
    scenario's. RobotError if it cannot be reached; NotConfirmedError if not allowed."""
    with threadpool_limits(limits=1):
        return _run(sc, cfg, host, seed, confirm, realtime_kernel, source or sc.name, live)


def _run(sc, cfg, host, seed, confirm, realtime_kernel, source, live) -> RunResult:
    if cfg.control_period != CYCLE:
        raise ConfigError(f"control_period: a Franka is controlled every {CYCLE} s "
                          f"(the robot file has {cfg.control_period})")  # fmt: skip
    cfg = with_speed(cfg, sc)
    model = build_robot_model(cfg)
    dt = cfg.control_period
    n = round(sc.duration / dt)
    if live is None:
        scripted = sc.scripted_obstacles(seed)
        obstacles = ScriptedSource(scripted.track(np.arange(n) * dt), scripted.radius, dt)
    else:
        obstacles = PerceivedSource(live)
    first = obstacles.first()
    motion = plan_motion(sc, cfg, model, first, source)
    # the planner process is forked before franky's threads and sockets exist
    replans = None if motion.replanner is None else AsyncReplans(motion.replanner,
                                                                  motion.replan_steps)  # fmt: skip
    planner: dict | None = None
    try:
        robot = _start(host, model, cfg, motion.q0, confirm, realtime_kernel)
        ctrl = CartesianController(cfg, model, sc.safety_margin)
        ctrl.dyn.update(*robot.read_joint_state())
        ctrl.set_path(motion.path)
        rec = RunLog(n, obstacles.slots)
        events = MotionEvents(sc, cfg, motion)
        loop = ControlLoop(RobotClock(robot, sc.duration, CHECK_EVERY), robot, ctrl, obstacles,
                           dt, replans, (), rec, events)  # fmt: skip
        end = loop.run(n, stop_on_fault=True)
        if end.cycles == 0:
            raise RobotError(end.stop_reason or f"robot at {host}: no control cycle ran")
        if replans is not None:
            planner = replans.finish()
            planner["rate_hz_while_moving"] = rate_while_moving(
                replans.answer_steps, rec["obstacle_position"][: end.cycles], dt
            )
    finally:
        if replans is not None and planner is None:
            replans.finish()  # the planner process ends with the run, however it ends
    log = rec.finish(obstacles.radius(), end.cycles)
    try:
        q_end, _ = robot.read_joint_state()
    except RobotError:
        q_end = log["q"][-1]
    goal = events.final_goal(replans)
    pos_err, ori_err = goal_error(ctrl, q_end, goal)
    summary = summarise(sc, cfg, seed, log, ctrl, pos_err, ori_err, 0, 0, 0)
    summary.update(
        robot={"kind": "franka", "host": host, "description": cfg.description},
        collisions=None,  # not observed on a robot
        contact_steps=None,
        table_contacts=None,
        stop_reason=end.stop_reason,
        success=bool(summary["success"] and not end.stop_reason),
        skill=sc.skill,
        goal_pose=[float(v) for v in goal],
        obstacle_radius_m=log["obstacle_radius"].tolist(),
        obstacle_feed_rejected=obstacles.feed.rejected,
        obstacle_feed_rejected_by=dict(obstacles.feed.rejected_by),
    )
    if live is not None:
        summary["live_obstacles"] = live.figures()
    summary["control"]["mode"] = "robot"
    summary["control"].update(loop.clock.figures(end.cycles, log["cycle_us"]))
    if planner is not None:
        summary["planner"] = planner
    return RunResult(summary, log)


def _start(host, model, cfg, q0, confirm, realtime_kernel) -> FrankaRobot:
    """Connect, ask, and bring the arm to the start configuration q0 (stopped again if that
    is interrupted)."""
    robot = FrankaRobot(host, model, cfg.torque_rate_limit * CYCLE, realtime=realtime_kernel)
    q_now, _ = robot.read_joint_state()
    question = (f"move the arm at {host} from {np.round(q_now, 3).tolist()} to the start "
                f"{np.round(q0, 3).tolist()} (rad)?")  # fmt: skip
    if confirm is not None and not confirm(question):
        raise NotConfirmedError("the arm was not moved")
    try:
        robot.move_to(q0, START_SPEED)
    except BaseException:  # Ctrl-C during the move included: the arm stops where it is
        robot.stop()
        raise
    return robot
