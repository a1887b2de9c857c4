"""Run one scenario in lock-step simulated time and gather its log and summary figures."""

from __future__ import annotations

import gc
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from controller.controller import CartesianController
from controller.ik import solve_ik
from controller.interface import ObstacleState
from controller.obstacle_feed import ObstacleFeed
from controller.pose_path import PosePath
from controller.quaternion import matrix_to_quat, quat_angle, quat_to_matrix
from controller.robot_config import RobotConfig
from controller.robot_model import RobotModel, build_robot_model
from model.config_io import ConfigError
from replanning.replan_loop import AsyncReplans, LockstepReplans, rate_while_moving
from replanning.replanner import Replanner, ReplanSettings
from robots.live_obstacles import WORKSPACE, LiveObstacles
from sim.fault_report import fault_report
from sim.faults import FaultInjector
from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import build_scene
from sim.resident_memory import resident_mb
from sim.run_checks import start_overlap_problem
from sim.run_log import RunLog
from sim.scenario import GeodesicPath, Scenario

DEADLINE_US = 1000.0
TAIL_US = 80.0  # a real-time cycle's work after its re-plan share: contacts and logging


@dataclass
class RunResult:
    summary: dict[str, Any]
    log: dict[str, np.ndarray]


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
    sc: Scenario, cfg: RobotConfig, panda: RobotModel, obstacles: ObstacleState, source: str
) -> Motion:
    """The scenario's motion. Waypoints: joined by straight lines and slerp from the start. A
    geodesic: planned on the skill's shipped model from path.start (or, without the obstacle
    metric, the straight pose interpolation from the same start to the same goal)."""
    if not isinstance(sc.path, GeodesicPath):
        assert sc.start is not None
        if sc.start.joint is not None:
            q0 = np.array(sc.start.joint, dtype=float)
        else:
            q0 = solve_start(cfg, panda, np.array(sc.start.pose))
        start_pose = _tcp_pose(panda, q0)
        poses = np.array(sc.path.poses, dtype=float)
        if (
            np.linalg.norm(poses[0, :3] - start_pose[:3]) > 1e-3
            or quat_angle(poses[0, 3:], start_pose[3:]) > 1e-3
        ):
            poses = np.vstack([start_pose, poses])
        return Motion(q0, PosePath.from_waypoints(poses, cfg.timing), poses[-1])
    from sim.geodesic_setup import skill_planner

    sp = skill_planner(sc, source)
    q0 = solve_start(cfg, panda, sp.start, sp.ik_seed)  # the start IK of the skill's demos
    start_pose = _tcp_pose(panda, q0)
    if not sc.path.obstacle_metric:
        path = PosePath.from_waypoints(np.array([start_pose, sp.goal]), cfg.timing)
        return Motion(q0, path, sp.goal)
    g = sc.path
    settings = ReplanSettings(eta=g.eta, inflate=g.inflate, clearance=g.clearance,
                              keep_clear=g.keep_clear, plan_speed=g.plan_speed,
                              horizon=g.horizon)  # fmt: skip
    replanner = Replanner(sp.planner, sp.goal, cfg.timing, settings)
    path = replanner.first_path(start_pose, obstacles)
    steps = max(1, round(g.replan_period / cfg.control_period))
    return Motion(q0, path, sp.goal, replanner, steps, start_pose)


def _tcp_pose(panda: RobotModel, q: np.ndarray) -> np.ndarray:
    from controller.dynamics import RobotDynamics

    dyn = RobotDynamics(panda)
    dyn.update(q, np.zeros(7))
    return np.concatenate([dyn.tcp_position, matrix_to_quat(dyn.tcp_rotation)])


def _with_speed(cfg: RobotConfig, sc: Scenario) -> RobotConfig:
    if sc.max_linear_velocity is None or sc.max_linear_velocity >= cfg.timing.max_linear_velocity:
        return cfg
    timing = cfg.timing.model_copy(update={"max_linear_velocity": sc.max_linear_velocity})
    return cfg.model_copy(update={"timing": timing})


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
        return _run(sc, cfg, seed, distance_constraints, progress, source, realtime, pin, viewer,
                    perceived)  # fmt: skip


def _run(
    sc: Scenario,
    cfg: RobotConfig,
    seed: int,
    distance_constraints: bool,
    progress: bool,
    source: str | None,
    realtime: bool,
    pin: bool,
    viewer: bool = False,
    perceived: LiveObstacles | None = None,
) -> RunResult:
    cfg = _with_speed(cfg, sc)
    panda = build_robot_model(cfg)
    obstacles = sc.scripted_obstacles(seed)
    dt = cfg.control_period
    n = round(sc.duration / dt)
    k_obs = len(obstacles.specs)
    track = obstacles.track(np.arange(n) * dt)  # every step's obstacle state, before the loop
    faults = FaultInjector(sc.faults, dt, seed)
    faults.hide_until_they_appear(track)
    # what the controller and the planner see: checked (NaN rejected; a perceived sphere also
    # when stale or outside the workspace)
    feed = ObstacleFeed(None if perceived is None else WORKSPACE)
    first = track.state(0) if perceived is None else feed.accept(*perceived.read())
    if perceived is not None:
        k_obs = perceived.slots
    motion = plan_motion(sc, cfg, panda, first, source or sc.name)
    if (why := start_overlap_problem(cfg, motion.q0, first, sc.safety_margin)) is not None:
        raise ConfigError(f"{source or sc.name}: {why}")
    scene = build_scene(cfg, (obstacles.radius if perceived is None else first.radius).tolist())
    radii = first.radius.copy()
    robot = MujocoPanda(scene)
    robot.set_joint_state(motion.q0)
    live = None
    if viewer:
        from sim.live_viewer import LiveViewer

        live = LiveViewer(robot.model, robot.data)
    ctrl = CartesianController(cfg, panda, sc.safety_margin, distance_constraints)
    ctrl.dyn.update(motion.q0, np.zeros(7))
    ctrl.set_path(motion.path)
    goal = motion.goal
    legs = [motion.goal, motion.start_pose]  # a repeated skill goes to legs[0], then legs[1], ...
    replans: LockstepReplans | AsyncReplans | None = None
    if motion.replanner is not None:
        if realtime:
            if pin:
                os.sched_setaffinity(0, {0})
            replans = AsyncReplans(motion.replanner, motion.replan_steps, 1 if pin else None)
        else:
            replans = LockstepReplans(motion.replanner, motion.replan_steps)

    rec = RunLog(n, k_obs)
    log = rec.arrays
    planner_pid = replans.proc.pid if isinstance(replans, AsyncReplans) else None
    cycle_start = np.zeros(n)
    cycle_start.fill(0.0)  # every page written now
    replaced = sc.replace_path is None
    contacts_now: set[tuple[int, int]] = set()
    collisions = contact_steps = 0
    table = np.array([scene.table_geom_id])
    table_now: set[tuple[int, int]] = set()
    table_contacts = 0
    wall0 = time.perf_counter()
    gc_was_enabled = gc.isenabled()
    gc.disable()  # a 1 kHz loop must not be paused by the collector; re-enabled below
    try:
        bar = tqdm(
            total=n, unit="step", desc=sc.name, disable=not progress, mininterval=0.5, leave=False
        )
        for i in range(n):
            t = i * dt
            if realtime:
                cycle_start[i] = pace(wall0, t, spin=pin)
            c0 = time.perf_counter()
            if not replaced and t >= sc.replace_path.at:
                ctrl.set_path(PosePath.from_waypoints(np.array(sc.replace_path.poses), cfg.timing))
                goal = np.array(sc.replace_path.poses[-1])
                replaced = True
            if perceived is None:
                obs = track.state(i)
            else:  # the spheres as perceived now, checked
                obs = feed.accept(*perceived.read())
                if not np.array_equal(obs.radius, radii):
                    robot.set_obstacle_radii(obs.radius)
                    radii = obs.radius.copy()
            robot.set_obstacles(obs)
            if faults:
                if replans is not None:
                    if i == faults.kill_step:
                        replans.kill()
                    replans.delay = faults.planner_delay(i)
                ctrl.force_infeasible = faults.qp_infeasible(i)
            seen = (feed.accept(faults.obstacle_feed(i, robot.read_obstacles()))
                    if perceived is None else obs)  # fmt: skip
            if replans is not None and i > 0 and not realtime:
                r0 = time.perf_counter()
                replans.step(i, ctrl, seen)
                log["replan_us"][i] = (time.perf_counter() - r0) * 1e6
            q, dq = robot.read_joint_state()
            t0 = time.perf_counter()
            info = ctrl.step(*faults.joint_state(q, dq), seen)
            step_us = (time.perf_counter() - t0) * 1e6
            if sc.repeat and info.path_done and replans is not None:
                replans.leg(i, ctrl, legs[(replans.legs + 1) % 2], seen)
            robot.write_torque(info.tau)
            robot.step()
            if replans is not None and i > 0 and realtime:
                # at the end of the cycle, reading or switching in an answer only if the time
                # left in this millisecond allows (replanning.replan_loop.READ_US, SWITCH_US)
                r0 = time.perf_counter()
                left_us = dt * 1e6 - (r0 - c0) * 1e6 - TAIL_US
                replans.step(i, ctrl, seen, budget_us=left_us)
                log["replan_us"][i] = (time.perf_counter() - r0) * 1e6
            now = robot.robot_obstacle_contacts()
            collisions += len(now - contacts_now)
            contact_steps += bool(now)
            log["obstacle_contact"][i] = bool(now)
            contacts_now = now
            on_table = robot.robot_world_contacts(table)
            table_contacts += len(on_table - table_now)
            log["table_contact"][i] = bool(on_table)
            table_now = on_table

            rec.record(i, t, q, dq, info, obs.position, step_us)
            log["cycle_us"][i] = (time.perf_counter() - c0) * 1e6
            if live is not None:
                live.step(i)
            if i % 100 == 0:
                bar.update(100 if i + 100 <= n else n - i)
                if i % 1000 == 0:  # two small file reads a second
                    child = resident_mb(planner_pid) if planner_pid else np.nan
                    log["rss_mb"][i // 1000] = (resident_mb(), child)
        bar.close()
    finally:
        if gc_was_enabled:
            gc.enable()
        if live is not None:
            live.close()
    log = rec.finish(obstacles.radius if perceived is None else radii)

    q_end, _ = robot.read_joint_state()
    ctrl.dyn.update(q_end, np.zeros(7))
    if sc.repeat and replans is not None:
        goal = legs[replans.legs % 2]  # the goal of the leg it was on
    pos_err = float(np.linalg.norm(ctrl.dyn.tcp_position - goal[:3]))
    ori_err = float(np.degrees(quat_angle(matrix_to_quat(ctrl.dyn.tcp_rotation), goal[3:])))
    summary = summarise(
        sc, cfg, seed, log, ctrl, pos_err, ori_err, collisions, contact_steps, table_contacts
    )
    summary["skill"] = sc.skill
    summary["goal_pose"] = [float(v) for v in goal]
    summary["obstacle_radius_m"] = log["obstacle_radius"].tolist()
    if replans is not None:
        summary["planner"] = replans.finish()
        summary["planner"]["rate_hz_while_moving"] = rate_while_moving(
            replans.answer_steps, log["obstacle_position"], dt
        )
        log["latent_curve_step"], log["latent_curves"] = thinned_curves(replans.curves.items())
    if realtime:
        summary["control"].update(realtime_figures(cycle_start, log["cycle_us"], dt))
    summary["obstacle_feed_rejected"] = feed.rejected
    if perceived is not None:
        summary["obstacle_feed_rejected_by"] = dict(feed.rejected_by)
        summary["live_obstacles"] = {"address": list(perceived.address),
                                     "received": perceived.received,
                                     "malformed": perceived.malformed}  # fmt: skip
    if faults:
        summary["faults"] = fault_report(faults, summary, log, feed, cfg, sc)
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    summary["distance_constraints"] = distance_constraints
    return RunResult(summary, log)


def thinned_curves(
    curves: list[tuple[int, np.ndarray]], keep: int = 60
) -> tuple[np.ndarray, np.ndarray]:
    """(steps (M,), latent curves (M, N, 2)) of at most `keep` of the paths switched in, evenly
    spread over the run, the first and the last among them (for the run's latent figure)."""
    if not curves:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 0, 2))
    pick = np.unique(np.linspace(0, len(curves) - 1, min(keep, len(curves))).round().astype(int))
    return (np.array([curves[k][0] for k in pick], dtype=np.int64),
            np.stack([curves[k][1] for k in pick]))  # fmt: skip


def pace(wall0: float, t: float, spin: bool = False) -> float:
    """Wait until wall-clock time wall0 + t; returns the time the cycle starts, relative to
    wall0. spin: busy-wait all the way, for a loop with a core of its own (a core that sleeps
    between cycles wakes up slow: measured here, the control step's median 450-500 us paced
    with sleeps against 280-350 us spinning); else sleep, then spin for the last 0.2 ms."""
    target = wall0 + t
    now = time.perf_counter()
    if not spin and target - now > 0.0003:
        time.sleep(target - now - 0.0002)
    while (now := time.perf_counter()) < target:
        pass
    return now - wall0


def realtime_figures(cycle_start: np.ndarray, cycle_us: np.ndarray, dt: float) -> dict[str, Any]:
    """Deadline figures of a paced run: cycles over one period, the largest gap between the
    starts of consecutive cycles, and how far behind the clock the loop ever ran."""
    gaps = np.diff(cycle_start) * 1e3
    late = (cycle_start - np.arange(len(cycle_start)) * dt) * 1e3
    return {
        "mode": "realtime",
        "cycle_us_p50": float(np.percentile(cycle_us, 50)),
        "cycle_us_p99": float(np.percentile(cycle_us, 99)),
        "cycle_us_max": float(cycle_us.max()),
        "cycle_overruns": int(np.count_nonzero(cycle_us > dt * 1e6)),
        "cycle_overrun_share": float(np.mean(cycle_us > dt * 1e6)),
        "max_gap_ms": float(gaps.max()) if len(gaps) else 0.0,
        "max_behind_ms": float(late.max()),
    }


AFTER_CONTACT_S = 0.1  # s: a limit excursion that begins this soon after a contact is its


def limit_violations(
    cfg: RobotConfig, log: dict[str, np.ndarray], after_contact: bool = False
) -> dict[str, int]:
    """Control steps at which any joint is beyond its URDF position, velocity or torque limit.
    after_contact: only the steps of excursions (consecutive steps beyond a limit) that began
    while the arm was pushed: an obstacle or the table touching it, the AFTER_CONTACT_S after,
    and the braking that follows without a break until the controller has the arm back within
    its own bounds (the arm moved by the contact, not by its torque)."""
    lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
    q, dq, tau = log["q"], log["dq"], log["tau"]
    beyond = {
        "joint_position": np.any((q < lo - 1e-6) | (q > hi + 1e-6), axis=1),
        "joint_velocity": np.any(np.abs(dq) > np.array(cfg.velocity_limit), axis=1),
        "torque": np.any(np.abs(tau) > np.array(cfg.torque_limit) + 1e-9, axis=1),
    }
    if not after_contact:
        return {k: int(np.count_nonzero(v)) for k, v in beyond.items()}
    touched = log["obstacle_contact"] | log.get("table_contact", False)
    braking = log["fallback"] & ~log["relaxed"]
    window = round(AFTER_CONTACT_S / cfg.control_period)
    pushed = np.zeros(len(touched), dtype=bool)
    since = window + 1  # steps since the last contact
    for i in range(len(touched)):
        since = 0 if touched[i] else since + 1
        pushed[i] = since <= window or (braking[i] and i > 0 and pushed[i - 1])
    out = {}
    for key, v in beyond.items():
        starts = np.flatnonzero(v & ~np.r_[False, v[:-1]])
        ends = np.flatnonzero(v & ~np.r_[v[1:], False])
        out[key] = int(sum(e - b + 1 for b, e in zip(starts, ends, strict=True)
                           if pushed[b]))  # fmt: skip
    return out


def summarise(
    sc: Scenario,
    cfg: RobotConfig,
    seed: int,
    log: dict[str, np.ndarray],
    ctrl: CartesianController,
    pos_err: float,
    ori_err: float,
    collisions: int,
    contact_steps: int,
    table_contacts: int,
) -> dict[str, Any]:
    """The figures of summary.json (keys as docs/usage.md names them)."""
    track = np.linalg.norm(log["command_pose"][:, :3] - log["tcp_pose"][:, :3], axis=1)
    track_deg = np.degrees(quat_angle(log["command_pose"][:, 3:], log["tcp_pose"][:, 3:]))
    violations = limit_violations(cfg, log)
    finite = bool(np.all(np.isfinite(log["tau"])) and np.all(np.isfinite(log["q"])))
    min_clear = float(np.min(log["clearance"])) if len(log["clearance"]) else float("inf")
    min_table = float(np.min(log["table_clearance"], initial=np.inf))
    step_us = log["step_us"]
    success = (
        pos_err <= sc.goal_position_tolerance
        and ori_err <= sc.goal_orientation_tolerance_deg
        and collisions == 0
        and table_contacts == 0
        and sum(violations.values()) == 0
        and finite
    )
    return {
        "scenario": sc.name,
        "seed": seed,
        "success": bool(success),
        "duration_s": sc.duration,
        "goal_position_error_m": pos_err,
        "goal_orientation_error_deg": ori_err,
        "collisions": collisions,
        "contact_steps": contact_steps,
        # the arm's contacts with the table begun (the base standing on it excluded by MuJoCo)
        "table_contacts": table_contacts,
        "min_table_clearance_m": min_table if np.isfinite(min_table) else None,
        "min_clearance_m": min_clear if np.isfinite(min_clear) else None,
        "safety_margin_m": sc.safety_margin,
        "tracking_rms_m": float(np.sqrt(np.mean(track**2))),
        "tracking_rms_deg": float(np.sqrt(np.mean(track_deg**2))),
        "limit_violations": violations,
        # of those steps: while an obstacle touched the arm or just after (pushed by it)
        "limit_violations_after_contact": limit_violations(cfg, log, after_contact=True),
        "non_finite": not finite,
        "control": {
            "steps": len(step_us),
            "step_us_p50": float(np.percentile(step_us, 50)),
            "step_us_p99": float(np.percentile(step_us, 99)),
            "step_us_max": float(np.max(step_us)),
            "deadline_misses": int(np.count_nonzero(step_us > DEADLINE_US)),
            "qp_fallbacks": ctrl.counters.qp_fallbacks,
            "qp_fallback_reasons": dict(ctrl.counters.fallback_reasons),
            "qp_relaxed": ctrl.counters.relaxed,  # of the fallbacks: the barriers gave way
            # of the others (braked): the braking QP failed too, its damping clipped
            "qp_braked_by_clipping": ctrl.counters.braked_by_clipping,
            # steps at which the QP's obstacle-distance barrier held the arm back (bound)
            "qp_obstacle_active_steps": int(np.count_nonzero(log["qp_obstacle_active"])),
            "numerical_faults": ctrl.counters.numerical_faults,
            "mode": "lockstep",
        },
    }
