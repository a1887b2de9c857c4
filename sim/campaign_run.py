"""One run of a scenario campaign: a drawn scenario YAML, run in lock-step, reduced to a table row.

A row holds what the campaign judges (the outcome class, clearance, collisions, limit violations,
fallbacks by kind, goal error, time to goal) and what it sorts runs by: the fastest obstacle
speed near the arm (a sphere's speed while its surface is within the QP's influence distance of
a link) and the liveness class, `parked` (some sphere comes to rest within its radius + the
safety margin + 5 cm of the obstacle-free geodesic, the demonstrated way from this start to this
goal, or stays that near it over the whole second half of the run) or `transient` (every other
run: each sphere near the path only for part of it).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from controller.dynamics import RobotDynamics
from controller.link_distances import LinkDistances
from controller.quaternion import quat_angle
from controller.robot_config import RobotConfig, load_robot_config
from controller.robot_model import build_panda_model
from model.config_io import ConfigError
from sim.obstacle_motion import LinearMotion, StaticMotion
from sim.scenario import Scenario, load_scenario

PARKED_NEAR = 0.05  # m beyond radius + margin: a sphere at rest this near the path parks on it
SPEED_EVERY = 10  # steps between the samples of the obstacles' distance to the arm


def rest_positions(sc: Scenario) -> list[tuple[int, np.ndarray]]:
    """(obstacle index, centre) of each sphere that comes to rest: static, or a linear motion's
    end (circles, oscillations and wanders never rest)."""
    out = []
    for k, o in enumerate(sc.obstacles):
        if isinstance(o.motion, StaticMotion):
            out.append((k, np.array(o.motion.position)))
        elif isinstance(o.motion, LinearMotion):
            out.append((k, np.array(o.motion.end)))
    return out


def liveness_class(sc: Scenario, free_path: np.ndarray, positions: np.ndarray | None = None,
                   times: np.ndarray | None = None) -> str:
    """`parked` if a sphere comes to rest within radius + margin + PARKED_NEAR of the
    obstacle-free path's positions (N, 3), or, given the spheres' logged `positions` (T, K, 3)
    at `times`, never leaves that neighbourhood over the run's second half (an oscillation or a
    circle about a point on the path: near it all along, not for part of the run); else
    `transient`."""
    def reach(k: int) -> float:
        return sc.obstacles[k].radius + sc.safety_margin + PARKED_NEAR

    for k, c in rest_positions(sc):
        if float(np.min(np.linalg.norm(free_path - c, axis=1))) <= reach(k):
            return "parked"
    if positions is None or times is None or positions.shape[1] == 0:
        return "transient"
    late = positions[times >= 0.5 * times[-1]][::SPEED_EVERY]
    for k in range(late.shape[1]):
        gap = np.min(np.linalg.norm(late[:, k, None, :] - free_path[None], axis=2), axis=1)
        if np.all(gap <= reach(k)):
            return "parked"
    return "transient"


def fastest_near_arm(cfg: RobotConfig, log: dict[str, np.ndarray], influence: float) -> float:
    """The largest obstacle speed (m/s) at a moment its surface was within `influence` of a
    link, sampled every SPEED_EVERY steps; 0 when none came that near."""
    pos = log["obstacle_position"]
    if pos.shape[1] == 0:
        return 0.0
    dt = float(log["time"][1] - log["time"][0]) if len(log["time"]) > 1 else cfg.control_period
    vel = np.gradient(pos, dt, axis=0)
    panda = build_panda_model(cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, cfg.capsules)
    radius = log["obstacle_radius"]
    fastest = 0.0
    for i in range(0, len(pos), SPEED_EVERY):
        dyn.update(log["q"][i], np.zeros(7))
        ld.place(dyn)
        a, b = ld.a_world, ld.b_world
        ab = b - a
        for k in range(pos.shape[1]):
            t = np.clip(np.einsum("ij,ij->i", pos[i, k] - a, ab) / np.einsum("ij,ij->i", ab, ab),
                        0.0, 1.0)  # fmt: skip
            gap = np.linalg.norm(a + t[:, None] * ab - pos[i, k], axis=1) - ld.radius - radius[k]
            if gap.min() < influence:
                fastest = max(fastest, float(np.linalg.norm(vel[i, k])))
    return fastest


def time_to_goal(sc: Scenario, log: dict[str, np.ndarray], goal: np.ndarray) -> float | None:
    """The first time after which the TCP stays within the goal tolerances, or None."""
    err = np.linalg.norm(log["tcp_pose"][:, :3] - goal[:3], axis=1)
    deg = np.degrees(quat_angle(log["tcp_pose"][:, 3:], goal[3:]))
    ok = (err <= sc.goal_position_tolerance) & (deg <= sc.goal_orientation_tolerance_deg)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    first = 0 if len(bad) == 0 else int(bad[-1]) + 1
    return float(log["time"][first])


def commanded_violations(summary: dict[str, Any]) -> int:
    """Steps beyond a joint limit that no obstacle contact explains (the arm's own doing)."""
    return sum(summary["limit_violations"].values()) - sum(
        summary["limit_violations_after_contact"].values()
    )


def outcome(summary: dict[str, Any], margin: float) -> str:
    """The run's class, worst first: limit_violation (beyond a joint or torque limit by the
    controller's own torque, not pushed there by an obstacle), collision, below_margin
    (clearance under margin - 2 mm), reached (the goal within tolerance), stopped_short."""
    if commanded_violations(summary) > 0 or summary["non_finite"]:
        return "limit_violation"
    if summary["collisions"] > 0 or summary["table_contacts"] > 0:
        return "collision"
    clear = summary["min_clearance_m"]
    if clear is not None and clear < margin - 0.002:
        return "below_margin"
    return "reached" if summary["goal_reached"] else "stopped_short"


def run_one(scenario_file: str, seed: int, run_dir: str | None, free_path: list | None,
            guaranteed_speed: float) -> dict[str, Any]:  # fmt: skip
    """Run one scenario file in lock-step and return its table row (a run the controller
    refuses is a row with outcome `refused` and the reason). `run_dir`: where its summary.json
    goes (None: nowhere)."""
    from sim.run_scenario import run_scenario

    cfg = load_robot_config(None)
    sc = load_scenario(scenario_file)
    row: dict[str, Any] = {"scenario": scenario_file, "name": sc.name, "seed": seed,
                           "skill": sc.skill, "obstacles": len(sc.obstacles)}  # fmt: skip
    path = np.zeros((0, 3)) if free_path is None else np.asarray(free_path, dtype=float)
    moving = [o for o in sc.obstacles if not isinstance(o.motion, StaticMotion)]
    try:
        result = run_scenario(sc, cfg, seed, progress=False, source=scenario_file)
    except (ConfigError, ValueError) as exc:
        row.update(outcome="refused", reason=str(exc))
        return row
    s, log = result.summary, result.log
    row["liveness"] = (liveness_class(sc, path, log["obstacle_position"], log["time"])
                       if len(path) else "transient")  # fmt: skip
    goal = np.asarray(s["goal_pose"], dtype=float)
    s["goal_reached"] = bool(
        s["goal_position_error_m"] <= sc.goal_position_tolerance
        and s["goal_orientation_error_deg"] <= sc.goal_orientation_tolerance_deg
    )
    speed = fastest_near_arm(cfg, log, cfg.qp.influence_distance)
    c = s["control"]
    reasons = c["qp_fallback_reasons"]
    row.update(
        outcome=outcome(s, sc.safety_margin),
        guaranteed=bool(not moving or speed <= guaranteed_speed),
        min_clearance_m=s["min_clearance_m"],
        collisions=s["collisions"],
        table_contacts=s["table_contacts"],
        position_limit_steps=s["limit_violations"]["joint_position"],
        velocity_limit_steps=s["limit_violations"]["joint_velocity"],
        torque_limit_steps=s["limit_violations"]["torque"],
        limit_steps_after_contact=sum(s["limit_violations_after_contact"].values()),
        qp_fallbacks=c["qp_fallbacks"],
        qp_relaxed=c["qp_relaxed"],
        qp_braked=c["qp_fallbacks"] - c["qp_relaxed"],
        qp_max_iter=reasons.get("PROXQP_MAX_ITER_REACHED", 0),
        qp_infeasible=reasons.get("PROXQP_PRIMAL_INFEASIBLE", 0)
        + reasons.get("PROXQP_DUAL_INFEASIBLE", 0),
        goal_reached=s["goal_reached"],
        goal_error_m=s["goal_position_error_m"],
        goal_error_deg=s["goal_orientation_error_deg"],
        time_to_goal_s=time_to_goal(sc, log, goal),
        duration_s=sc.duration,
        safety_margin_m=sc.safety_margin,
        fastest_obstacle_speed_near_arm=speed,
        step_us_max=c["step_us_max"],
    )
    if run_dir is not None:
        out = Path(run_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(s, indent=2, allow_nan=False) + "\n")
    return row
