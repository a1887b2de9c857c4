"""Run one scenario on the simulated Panda in MuJoCo, lock-step or paced to the wall clock, and
gather its log and summary figures."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from app.clocks import LockstepClock, WallClock
from app.control_loop import ControlLoop
from app.fault_report import fault_report
from app.motion import MotionEvents, plan_motion, with_speed
from app.obstacle_sources import PerceivedSource, ScriptedSource
from app.run_log import RunLog
from app.run_summary import goal_error, summarise, thinned_curves
from controller.controller import CartesianController
from controller.robot_config import RobotConfig
from controller.robot_model import build_robot_model
from replanning.replan_loop import AsyncReplans, LockstepReplans, rate_while_moving
from robots.live_obstacles import LiveObstacles
from sim.faults import FaultInjector
from sim.mujoco_robot import MujocoPanda
from sim.mujoco_world import MujocoWorld
from sim.panda_scene import build_scene
from sim.scenario import Scenario


@dataclass
class RunResult:
    summary: dict[str, Any]
    log: dict[str, np.ndarray]


def run_scenario(
    sc: Scenario,
    cfg: RobotConfig,
    seed: int = 0,
    distance_constraints: bool = True,
    progress: bool = True,
    source: str | None = None,
    realtime: bool = False,
    pin: bool = False,
    viewer: bool = False,
    perceived: LiveObstacles | None = None,
) -> RunResult:
    """Simulate `sc` for its duration with the safety-filtered controller at 1 kHz.

    Lock-step (default): as fast as it computes, a geodesic re-planned synchronously every
    path.replan_period of simulated time while the obstacles move (deterministic). `realtime`:
    each step paced to the wall clock and the re-plans from the planner process, which the loop
    never waits for; `pin` puts the loop on CPU 0 and the planner on CPU 1. `source` names the
    scenario file in error messages. `viewer`: MuJoCo's passive viewer shows the run (the
    caller checks that a display exists, sim.live_viewer). BLAS and OpenMP run single-threaded
    meanwhile: their worker threads gain nothing on the loop's small matrices and, on a pinned
    core, stall it.
    `perceived` (realtime only): the obstacles are those a perception process sends
    (robots.live_obstacles), not the scenario's; the scene's spheres show them."""
    if perceived is not None and not realtime:
        raise ValueError("obstacles from a live feed need the wall clock (realtime)")
    with threadpool_limits(limits=1):
        return _run(sc, cfg, seed, distance_constraints, progress, source or sc.name, realtime,
                    pin, viewer, perceived)  # fmt: skip


def _run(
    sc: Scenario,
    cfg: RobotConfig,
    seed: int,
    distance_constraints: bool,
    progress: bool,
    source: str,
    realtime: bool,
    pin: bool,
    viewer: bool,
    perceived: LiveObstacles | None,
) -> RunResult:
    cfg = with_speed(cfg, sc)
    model = build_robot_model(cfg)
    dt = cfg.control_period
    n = round(sc.duration / dt)
    faults = FaultInjector(sc.faults, dt, seed)
    scripted = sc.scripted_obstacles(seed)
    if perceived is None:
        track = scripted.track(np.arange(n) * dt)  # every step's obstacle state, before the loop
        faults.hide_until_they_appear(track)
        obstacles = ScriptedSource(track, scripted.radius, dt, faults)
    else:
        obstacles = PerceivedSource(perceived)
    first = obstacles.first()
    motion = plan_motion(sc, cfg, model, first, source)
    robot = MujocoPanda(build_scene(cfg, first.radius.tolist()))
    robot.set_joint_state(motion.q0)
    ctrl = CartesianController(cfg, model, sc.safety_margin, distance_constraints)
    ctrl.dyn.update(motion.q0, np.zeros(7))
    ctrl.set_path(motion.path)
    replans: LockstepReplans | AsyncReplans | None = None
    if motion.replanner is not None:
        if realtime:
            if pin:
                os.sched_setaffinity(0, {0})
            replans = AsyncReplans(motion.replanner, motion.replan_steps, 1 if pin else None)
        else:
            replans = LockstepReplans(motion.replanner, motion.replan_steps)
    rec = RunLog(n, obstacles.slots)
    world = MujocoWorld(robot, n, viewer)
    events = MotionEvents(sc, cfg, motion)
    clock = WallClock(dt, n, spin=pin) if realtime else LockstepClock(dt)
    loop = ControlLoop(clock, robot, ctrl, obstacles, dt, replans, (world,), rec, events, faults)
    wall0 = time.perf_counter()
    try:
        loop.run(n, progress=sc.name if progress else None)
    finally:
        world.close()
    log = rec.finish(obstacles.radius())
    log["obstacle_contact"], log["table_contact"] = world.obstacle_contact, world.table_contact

    goal = events.final_goal(replans)
    pos_err, ori_err = goal_error(ctrl, robot.read_joint_state()[0], goal)
    summary = summarise(sc, cfg, seed, log, ctrl, pos_err, ori_err, world.collisions,
                        world.contact_steps, world.table_contacts)  # fmt: skip
    summary["skill"] = sc.skill
    summary["goal_pose"] = [float(v) for v in goal]
    summary["obstacle_radius_m"] = log["obstacle_radius"].tolist()
    if replans is not None:
        summary["planner"] = replans.finish()
        summary["planner"]["rate_hz_while_moving"] = rate_while_moving(
            replans.answer_steps, log["obstacle_position"], dt
        )
        log["latent_curve_step"], log["latent_curves"] = thinned_curves(replans.curves.items())
    summary["control"].update(clock.figures(n, log["cycle_us"]))
    feed = obstacles.feed
    summary["obstacle_feed_rejected"] = feed.rejected
    if perceived is not None:
        summary["obstacle_feed_rejected_by"] = dict(feed.rejected_by)
        summary["live_obstacles"] = perceived.figures()
    if faults:
        summary["faults"] = fault_report(faults, summary, log, feed, cfg, sc)
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    summary["distance_constraints"] = distance_constraints
    return RunResult(summary, log)
