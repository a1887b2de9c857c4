"""The figures of a run: summary.json's (goal error, clearance, contacts, limit violations, the
control step's times and fallbacks) from its log and its controller's counters."""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.controller import CartesianController
from controller.quaternion import matrix_to_quat, quat_angle
from controller.robot_config import RobotConfig
from sim.scenario import Scenario

DEADLINE_US = 1000.0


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


def goal_error(
    ctrl: CartesianController, q_end: np.ndarray, goal: np.ndarray
) -> tuple[float, float]:
    """(m, deg) between the TCP at joint configuration q_end and the goal pose."""
    ctrl.dyn.update(q_end, np.zeros(7))
    pos_err = float(np.linalg.norm(ctrl.dyn.tcp_position - goal[:3]))
    ori_err = float(np.degrees(quat_angle(matrix_to_quat(ctrl.dyn.tcp_rotation), goal[3:])))
    return pos_err, ori_err
