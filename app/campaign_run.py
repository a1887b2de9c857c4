"""One run of a scenario campaign: a drawn scenario YAML, run in lock-step, reduced to a table row.

A row holds what the campaign judges (the outcome class, clearance, collisions, limit violations,
fallbacks by kind, goal error, time to goal) and what it sorts runs by: the fastest obstacle
speed near the arm (a sphere's speed while its surface is within the QP's influence distance of
a link) and the liveness class, `parked` (some sphere comes to rest near the obstacle-free
motion, the demonstrated way from this start to this goal, or is near it for at least half of
the run; near: its centre within its radius + the safety margin + 5 cm of the TCP's path, or its
surface within the margin + 5 cm of a link's as the arm moves along that path) or `transient`
(every other run: each sphere near the motion for less than half of it). A run that stopped
short says why (`stop_reason`), and every run whether its goal was occupied at the end
(`goal_occupied`: a sphere within the margin of the arm placed at the goal at its end), and
which link, if any, a sphere held at the end (`held_at`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from controller.constraints import JointPositionLimit
from controller.dynamics import RobotDynamics
from controller.ik import IKError, solve_ik
from controller.kernels import distance_rows
from controller.link_distances import LinkDistances, segment_point_distance
from controller.quaternion import quat_angle, quat_to_matrix
from controller.robot_config import RobotConfig, load_robot_config
from controller.robot_model import build_robot_model
from model.config_io import ConfigError
from sim.obstacle_motion import LinearMotion, StaticMotion
from sim.scenario import Scenario, load_scenario

PARKED_NEAR = 0.05  # m beyond radius + margin: a sphere at rest this near the path parks on it
PARKED_SHARE = 0.5  # a sphere this near the path for this share of the run or more parks on it
SPEED_EVERY = 10  # steps between the samples of the obstacles' distance to the arm
RETREAT_NEAR = 0.02  # m beyond the margin: links this near a sphere must all retreat from it
RETREAT_TOLERANCE = 0.005  # m/s: a retreat speed below minus this, the sphere outpaces the arm
HELD_SHARE = 0.5  # a run whose QP obstacle rows bound in more of its steps was held by spheres
LIMIT_LOCK = 0.02  # rad: a joint this near the QP's joint-limit bound at the end is locked there
HELD_AT_SLACK = 0.01  # m beyond the margin: a sphere this near a link at the end holds it there
STOP_REASONS = ("touched", "goal_occupied", "pushed_off", "off_branch", "joint_limit", "walled_off",
                "held", "slowed")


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


Swept = tuple[np.ndarray, np.ndarray, np.ndarray]  # capsule ends a, b (n, 3) and radii (n,)


def swept_capsules(cfg: RobotConfig, configurations: np.ndarray) -> Swept:
    """(a, b, radius) of every collision capsule at each of `configurations` (n, 7), stacked:
    the volume the arm sweeps along a motion, in world coordinates."""
    panda = build_robot_model(cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, cfg.capsules)
    a, b = [], []
    for q in np.asarray(configurations, dtype=float):
        dyn.update(q, np.zeros_like(q))
        ld.place(dyn)
        a.append(ld.a_world.copy())
        b.append(ld.b_world.copy())
    n = len(a)
    return np.concatenate(a), np.concatenate(b), np.tile(np.asarray(ld.radius, dtype=float), n)


def swept_gap(swept: Swept, points: np.ndarray) -> np.ndarray:
    """(M,) each of `points` (M, 3)'s smallest distance to the surface of the swept capsules
    (negative inside one)."""
    a, b, radius = swept
    gap = np.full(len(points), np.inf)
    for k in range(len(a)):
        gap = np.minimum(gap, segment_point_distance(a[k], b[k], points) - radius[k])
    return gap


def liveness_class(sc: Scenario, free_path: np.ndarray, positions: np.ndarray | None = None,
                   swept: Swept | None = None) -> str:  # fmt: skip
    """`parked` if a sphere comes to rest near the obstacle-free motion, or, given the spheres'
    `positions` (T, K, 3) logged every control step, is near it for PARKED_SHARE of the run or
    more (a wander or an oscillation about a point on it, or a slow circle through it: the arm
    has less than half the run's time, in pieces, to pass where the sphere keeps coming back,
    while its free motion needs two thirds of it); else `transient`. Near the motion: the
    centre within radius + margin + PARKED_NEAR of the free path's TCP positions (N, 3), or,
    given the arm's `swept` capsules along it (swept_capsules), the sphere's surface within
    margin + PARKED_NEAR of theirs: a sphere at rest by the forearm's way to the goal blocks the
    motion as surely as one on the hand's."""
    def near(k: int, points: np.ndarray) -> np.ndarray:
        radius = sc.obstacles[k].radius
        reach = radius + sc.safety_margin + PARKED_NEAR
        gap = np.min(np.linalg.norm(points[:, None, :] - free_path[None], axis=2), axis=1)
        close = gap <= reach
        if swept is not None:
            close |= swept_gap(swept, points) - radius <= sc.safety_margin + PARKED_NEAR
        return close

    for k, c in rest_positions(sc):
        if bool(near(k, c[None])[0]):
            return "parked"
    if positions is None or positions.shape[1] == 0:
        return "transient"
    sampled = positions[::SPEED_EVERY]
    for k in range(sampled.shape[1]):
        if float(np.mean(near(k, sampled[:, k]))) >= PARKED_SHARE:
            return "parked"
    return "transient"


def retreat_speed(G: np.ndarray, approach: np.ndarray, dq_max: np.ndarray) -> float:
    """How fast the arm can at best move every near link away from a sphere at once, beyond the
    sphere's own approach: max t subject to G_j dq - approach_j >= t for each near pair j (G_j =
    n_j^T J_p, the pair's distance rate per joint velocity; approach_j = n_j . v_sphere) and
    |dq| <= dq_max (a linear program). Negative: the sphere closes on some link whatever the
    joints do within their limits (a sphere pushed into the base, or into a corner between two
    links that no joint opens)."""
    from scipy.optimize import linprog

    m, n = G.shape
    a_ub = np.hstack([-G, np.ones((m, 1))])
    bounds = [(-v, v) for v in dq_max] + [(None, None)]
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=a_ub, b_ub=-approach, bounds=bounds,
                  method="highs")  # fmt: skip
    return float(res.x[-1]) if res.success else -np.inf


def sphere_pairs(ld: LinkDistances, centre: np.ndarray, radius: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Each capsule's surface gap (m) to a sphere, its nearest surface point and the unit
    normal from the sphere to it, for the placed configuration."""
    a, b = ld.a_world, ld.b_world
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", centre - a, ab)
                / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)  # fmt: skip
    axis = a + t[:, None] * ab
    off = axis - centre
    length = np.maximum(np.linalg.norm(off, axis=1), 1e-12)
    normal = off / length[:, None]
    return length - ld.radius - radius, axis - ld.radius[:, None] * normal, normal


def near_rows(dyn: RobotDynamics, ld: LinkDistances,
              pairs: tuple[np.ndarray, np.ndarray, np.ndarray], velocity: np.ndarray,
              margin: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(G, approach) of `retreat_speed` for one sphere moving at `velocity`, over the links whose
    surface is within `margin` + RETREAT_NEAR of it (`pairs`: `sphere_pairs` of it); no rows
    when none is that near. `dyn` and `ld` hold the placed configuration."""
    gap, point, normal = pairs
    near = np.flatnonzero(gap < margin + RETREAT_NEAR)
    if len(near) == 0:
        return np.zeros((0, dyn.dq.shape[0])), np.zeros(0)
    zero = np.zeros((len(near), 3))
    G, _ = distance_rows(dyn.J_world, dyn.dJ_world, dyn.dq, ld.joint_count[near], point[near],
                         normal[near], zero, zero, gap[near], 0.0, 0.0, 0.0)  # fmt: skip
    return G, normal[near] @ velocity


def fastest_near_arm(cfg: RobotConfig, log: dict[str, np.ndarray], influence: float,
                     margin: float) -> tuple[float, float]:  # fmt: skip
    """(The largest obstacle speed (m/s) at a moment its surface was within `influence` of a
    link, 0 when none came that near; the arm's smallest `retreat_speed` at a moment a moving
    sphere's surface was within `margin` + RETREAT_NEAR of a link, from every sphere that near
    at once (static ones too: a link squeezed between two spheres retreats from neither), inf
    when none), sampled every SPEED_EVERY steps."""
    pos = log["obstacle_position"]
    if pos.shape[1] == 0:
        return 0.0, np.inf
    dt = float(log["time"][1] - log["time"][0]) if len(log["time"]) > 1 else cfg.control_period
    vel = np.gradient(pos, dt, axis=0)
    panda = build_robot_model(cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, cfg.capsules)
    moving = np.ptp(pos, axis=0).max(axis=1) > 1e-9
    dq_max = cfg.qp.velocity_margin * np.array(cfg.velocity_limit, dtype=float)
    radius = log["obstacle_radius"]
    fastest, retreat = 0.0, np.inf
    for i in range(0, len(pos), SPEED_EVERY):
        dyn.update(log["q"][i], np.zeros(7))
        ld.place(dyn)
        rows, approach, any_moving = [], [], False
        for k in range(pos.shape[1]):
            pairs = sphere_pairs(ld, pos[i, k], radius[k])
            if pairs[0].min() < influence:
                fastest = max(fastest, float(np.linalg.norm(vel[i, k])))
            G, a = near_rows(dyn, ld, pairs, vel[i, k], margin)  # a static sphere's is 0
            rows.append(G)
            approach.append(a)
            any_moving |= bool(moving[k] and len(a))
        if any_moving:
            retreat = min(retreat, retreat_speed(np.vstack(rows), np.concatenate(approach),
                                                 dq_max))  # fmt: skip
    return fastest, retreat


def at_goal(sc: Scenario, log: dict[str, np.ndarray], goal: np.ndarray) -> np.ndarray:
    """(steps,) whether the TCP was within the goal tolerances at each logged step."""
    err = np.linalg.norm(log["tcp_pose"][:, :3] - goal[:3], axis=1)
    deg = np.degrees(quat_angle(log["tcp_pose"][:, 3:], goal[3:]))
    return (err <= sc.goal_position_tolerance) & (deg <= sc.goal_orientation_tolerance_deg)


def time_to_goal(sc: Scenario, log: dict[str, np.ndarray], goal: np.ndarray) -> float | None:
    """The first time after which the TCP stays within the goal tolerances, or None."""
    ok = at_goal(sc, log, goal)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    first = 0 if len(bad) == 0 else int(bad[-1]) + 1
    return float(log["time"][first])


def arrival_time(sc: Scenario, log: dict[str, np.ndarray], goal: np.ndarray) -> float | None:
    """The first time the TCP came within the goal tolerances (whether it stayed or not), or
    None if it never did."""
    ok = np.flatnonzero(at_goal(sc, log, goal))
    return float(log["time"][ok[0]]) if len(ok) else None


def goal_occupied(log: dict[str, np.ndarray], goal: np.ndarray, cfg: RobotConfig,
                  margin: float) -> bool:  # fmt: skip
    """Whether, at the run's last step, a sphere's surface lies within `margin` of the arm placed
    at the goal pose, both in the configuration IK reaches from the run's last one (the arm's
    branch of its redundancy at the end) and in the one it reaches from the first (the branch
    the skill started in). Then the arm could not have been at the goal at the end, in either
    branch, without breaking the margin. A branch IK does not reach within the joint limits
    counts as unoccupied."""
    pos, radius = log["obstacle_position"], log["obstacle_radius"]
    if pos.shape[1] == 0:
        return False
    panda = build_robot_model(cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, cfg.capsules)
    for seed in (log["q"][-1], log["q"][0]):
        try:
            q = solve_ik(panda, goal[:3], quat_to_matrix(goal[3:]), seed,
                         np.array(cfg.position_min), np.array(cfg.position_max))  # fmt: skip
        except IKError:
            return False
        dyn.update(q, np.zeros_like(q))
        ld.place(dyn)
        if not any(sphere_pairs(ld, c, float(radius[k]))[0].min() < margin
                   for k, c in enumerate(pos[-1])):  # fmt: skip
            return False
    return True


def held_at(log: dict[str, np.ndarray], cfg: RobotConfig, margin: float) -> str:
    """The capsule (its label: the link, or the capsule's name) that a sphere lies within
    `margin` + HELD_AT_SLACK of at the run's last step, the nearest such pair's; "" if none.
    Of the runs that stopped short with the QP's obstacle rows bound, it tells a hand held
    beside a sphere the TCP's keep-out goes past from a forearm or an elbow held by one."""
    pos, radius = log["obstacle_position"], log["obstacle_radius"]
    if pos.shape[1] == 0:
        return ""
    panda = build_robot_model(cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, cfg.capsules)
    dyn.update(log["q"][-1], np.zeros(log["q"].shape[1]))
    ld.place(dyn)
    gaps = np.array([sphere_pairs(ld, c, float(radius[k]))[0] for k, c in enumerate(pos[-1])])
    k, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
    return cfg.capsules[j].label if gaps[k, j] < margin + HELD_AT_SLACK else ""


def reaches_goal_from(q: np.ndarray, goal: np.ndarray, cfg: RobotConfig) -> bool:
    """Whether IK from configuration q finds the goal pose within the QP's joint-limit bounds
    (JointPositionLimit: the URDF's less joint_limit_margin)."""
    bound = JointPositionLimit(cfg)
    try:
        solve_ik(build_robot_model(cfg), goal[:3], quat_to_matrix(goal[3:]), q, bound.lo, bound.hi)
    except IKError:
        return False
    return True


def stop_reason(summary: dict[str, Any], log: dict[str, np.ndarray], cfg: RobotConfig,
                occupied: bool, arrived: bool = False,
                goal: np.ndarray | None = None) -> str:  # fmt: skip
    """Why a run that did not reach the goal stopped short, the first that applies:
    `touched` (a sphere or the table touched a link), `goal_occupied` (`occupied`, the run's
    `goal_occupied`: the goal could not be held safely at its end), `pushed_off` (`arrived`:
    the TCP had been at the goal and was not at the end; at the goal the command holds still,
    so what moved the arm off was the QP keeping it from a sphere), `joint_limit` (a joint
    ended within LIMIT_LOCK of the QP's joint-limit bound: the arm, pushed or steered there,
    cannot follow the command that way; `off_branch` if moreover IK finds the `goal` within
    those bounds from the run's first configuration but not from its last: the arm was pushed
    into a branch of its redundancy from which no configuration near it reaches the goal, so
    no Cartesian command brings it there), `walled_off` (the QP's obstacle rows held the arm
    back in more than HELD_SHARE of the steps while most re-plans found the goal walled off by
    the keep-out and ran through the sphere), `held` (held back that long by a sphere the path
    goes past or through), `slowed` (neither: the command, slowed by re-plans and by waiting
    for the arm, ran out of time)."""
    if summary["collisions"] > 0 or summary["table_contacts"] > 0:
        return "touched"
    if occupied:
        return "goal_occupied"
    if arrived:
        return "pushed_off"
    q, bound = log["q"][-1], JointPositionLimit(cfg)  # the QP's joint-limit bounds
    if np.any(q - bound.lo < LIMIT_LOCK) or np.any(bound.hi - q < LIMIT_LOCK):
        if (goal is not None and reaches_goal_from(log["q"][0], goal, cfg)
                and not reaches_goal_from(q, goal, cfg)):  # fmt: skip
            return "off_branch"
        return "joint_limit"
    c, p = summary["control"], summary["planner"]
    if c["qp_obstacle_active_steps"] <= HELD_SHARE * max(c["steps"], 1):
        return "slowed"
    soft = p.get("soft_only", 0) / max(p.get("hard", 0) + p.get("soft_only", 0), 1)
    return "walled_off" if soft > 0.5 else "held"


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
            guaranteed_speed: float, robot: dict | None = None,
            free_sweep: list | None = None) -> dict[str, Any]:  # fmt: skip
    """Run one scenario file in lock-step and return its table row (a run the controller
    refuses is a row with outcome `refused` and the reason). `run_dir`: where its summary.json
    goes (None: nowhere); `robot`: the robot configuration (RobotConfig's fields; None:
    configs/robots/panda.yaml as it is now); `free_path`, `free_sweep`: the obstacle-free
    motion's TCP positions and the arm's configurations along it, for the liveness class."""
    from app.run_scenario import run_scenario

    cfg = load_robot_config(None) if robot is None else RobotConfig.model_validate(robot)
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
    swept = None if free_sweep is None else swept_capsules(cfg, np.asarray(free_sweep))
    row["liveness"] = (liveness_class(sc, path, log["obstacle_position"], swept)
                       if len(path) else "transient")  # fmt: skip
    goal = np.asarray(s["goal_pose"], dtype=float)
    s["goal_reached"] = bool(
        s["goal_position_error_m"] <= sc.goal_position_tolerance
        and s["goal_orientation_error_deg"] <= sc.goal_orientation_tolerance_deg
    )
    speed, retreat = fastest_near_arm(cfg, log, cfg.qp.influence_distance, sc.safety_margin)
    outpaced = bool(retreat < -RETREAT_TOLERANCE)  # no joint motion keeps every link away
    occupied = goal_occupied(log, goal, cfg, sc.safety_margin)
    arrived = arrival_time(sc, log, goal)
    c = s["control"]
    reasons = c["qp_fallback_reasons"]
    row.update(
        outcome=outcome(s, sc.safety_margin),
        guaranteed=bool(not moving or (speed <= guaranteed_speed and not outpaced)),
        outpaces_arm=outpaced,
        retreat_speed_min=None if np.isinf(retreat) else retreat,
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
        goal_occupied=occupied,
        stop_reason="" if s["goal_reached"] else stop_reason(s, log, cfg, occupied,
                                                             arrived is not None, goal),
        held_at=held_at(log, cfg, sc.safety_margin),
        goal_error_m=s["goal_position_error_m"],
        goal_error_deg=s["goal_orientation_error_deg"],
        time_to_goal_s=time_to_goal(sc, log, goal),
        goal_arrived_s=arrived,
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
