"""Run one scenario on a Franka through franky (robots.franka): a real FR3, or franky-sim's.

The same motion as in simulation (sim.run_scenario.plan_motion: the start configuration, the
first path and, for a geodesic scenario, the re-planner in its own process), on the robot's own
clock: each cycle waits for the robot's next state, steps the controller on it and the obstacles
of that instant (the scenario's scripts), and sends the torque. A real arm cannot be placed: the
run first asks (unless told yes), then brings it from where it stands to the start configuration
with libfranka's jerk-limited joint motion. On Ctrl-C, a lost connection or any fault of the loop
the motion stops (the robot brakes and holds) and the run still returns its summary and log, up
to the last cycle, with the reason. Contacts are not observed on a robot: `collisions` is None.
The obstacles are the scenario's scripted spheres, or those a perception process sends
(robots.live_obstacles), checked by the controller's ObstacleFeed against WORKSPACE.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from controller.controller import CartesianController
from controller.interface import ObstacleState
from controller.obstacle_feed import ObstacleFeed
from controller.quaternion import matrix_to_quat, quat_angle
from controller.robot_config import RobotConfig
from controller.robot_model import build_robot_model
from model.config_io import ConfigError
from replanning.replan_loop import AsyncReplans, rate_while_moving
from robots.franka import CYCLE, FrankaRobot, RobotError
from robots.live_obstacles import WORKSPACE, LiveObstacles
from sim.resident_memory import resident_mb
from sim.run_checks import start_overlap_problem
from sim.run_log import RunLog
from sim.run_scenario import TAIL_US, RunResult, _with_speed, plan_motion, summarise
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
    cfg = _with_speed(cfg, sc)
    model = build_robot_model(cfg)
    obstacles = sc.scripted_obstacles(seed)
    dt = cfg.control_period
    n = round(sc.duration / dt)
    track = obstacles.track(np.arange(n) * dt)
    feed = ObstacleFeed(WORKSPACE if live is not None else None)

    def seen_at(k: int) -> ObstacleState:
        """The obstacles at the scenario's step k (or now, from a live feed), checked."""
        if live is None:
            return feed.accept(track.state(k))
        return feed.accept(*live.read())

    at_start = seen = seen_at(0)
    motion = plan_motion(sc, cfg, model, at_start, source)
    if (why := start_overlap_problem(cfg, motion.q0, at_start, sc.safety_margin)) is not None:
        raise ConfigError(f"{source}: {why}")
    # the planner process is forked before franky's threads and sockets exist
    replans = None if motion.replanner is None else AsyncReplans(motion.replanner,
                                                                  motion.replan_steps)  # fmt: skip
    planner: dict | None = None
    try:
        robot = _start(host, model, cfg, motion.q0, confirm, realtime_kernel)
        ctrl = CartesianController(cfg, model, sc.safety_margin)
        rec = RunLog(n, len(obstacles.specs) if live is None else live.slots)
        count, stop_reason, seen = _loop(robot, ctrl, motion, replans, rec, seen_at, sc, dt)
        if count == 0:
            raise RobotError(stop_reason or f"robot at {host}: no control cycle ran")
        if replans is not None:
            planner = replans.finish()
            planner["rate_hz_while_moving"] = rate_while_moving(
                replans.answer_steps, rec["obstacle_position"][:count], dt
            )
    finally:
        if replans is not None and planner is None:
            replans.finish()  # the planner process ends with the run, however it ends
    log = rec.finish(obstacles.radius if live is None else seen.radius, count)
    try:
        q_end, _ = robot.read_joint_state()
    except RobotError:
        q_end = log["q"][-1]
    ctrl.dyn.update(q_end, np.zeros(7))
    goal = motion.goal
    pos_err = float(np.linalg.norm(ctrl.dyn.tcp_position - goal[:3]))
    ori_err = float(np.degrees(quat_angle(matrix_to_quat(ctrl.dyn.tcp_rotation), goal[3:])))
    summary = summarise(sc, cfg, seed, log, ctrl, pos_err, ori_err, 0, 0, 0)
    summary.update(
        robot={"kind": "franka", "host": host, "description": cfg.description},
        collisions=None,  # not observed on a robot
        contact_steps=None,
        table_contacts=None,
        stop_reason=stop_reason,
        success=bool(summary["success"] and not stop_reason),
        skill=sc.skill,
        goal_pose=[float(v) for v in goal],
        obstacle_radius_m=log["obstacle_radius"].tolist(),
        obstacle_feed_rejected=feed.rejected,
        obstacle_feed_rejected_by=dict(feed.rejected_by),
    )
    if live is not None:
        summary["live_obstacles"] = {"address": list(live.address), "received": live.received,
                                     "malformed": live.malformed}  # fmt: skip
    summary["control"]["mode"] = "robot"
    summary["control"]["cycles"] = count
    if planner is not None:
        summary["planner"] = planner
    return RunResult(summary, log)


def _loop(robot, ctrl, motion, replans, rec, seen_at, sc, dt):
    """The control cycles on the robot's clock until the scenario's end or a fault: (cycles
    run, why it stopped early or "", the obstacles last seen). The motion is stopped (the robot
    brakes and holds) however the loop ends."""
    log = rec.arrays
    stop_reason, count, seen = "", 0, None
    q, dq = robot.read_joint_state()
    ctrl.dyn.update(q, dq)
    ctrl.set_path(motion.path)
    gc_was_enabled = gc.isenabled()
    try:
        robot.start_torque()
        gc.disable()  # a 1 kHz loop must not be paused by the collector
        t_start = robot.time
        while count < len(log["time"]):
            robot.wait_for_cycle()
            c0 = time.perf_counter()
            q, dq = robot.read_joint_state()
            t = robot.time - t_start
            if t >= sc.duration:
                break
            if count % CHECK_EVERY == 0:
                robot.check_motion()
                if count % 1000 == 0:
                    log["rss_mb"][count // 1000] = (resident_mb(), np.nan)
            seen = seen_at(min(round(t / dt), len(log["time"]) - 1))  # at the robot's time
            t0 = time.perf_counter()
            info = ctrl.step(q, dq, seen)
            step_us = (time.perf_counter() - t0) * 1e6
            robot.write_torque(info.tau)
            if replans is not None:
                r0 = time.perf_counter()
                replans.step(count, ctrl, seen, budget_us=dt * 1e6 - (r0 - c0) * 1e6 - TAIL_US)
                log["replan_us"][count] = (time.perf_counter() - r0) * 1e6
            rec.record(count, t, q, dq, info, seen.position, step_us)
            log["cycle_us"][count] = (time.perf_counter() - c0) * 1e6
            count += 1
    except KeyboardInterrupt:
        stop_reason = "interrupted (Ctrl-C)"
    except RobotError as exc:
        stop_reason = str(exc)
    except Exception as exc:  # a fault of the loop: the robot must still be stopped
        stop_reason = f"{type(exc).__name__}: {exc}"
    finally:
        why = robot.stop()
        if gc_was_enabled:
            gc.enable()
    return count, stop_reason or (why or ""), seen_at(0) if seen is None else seen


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
