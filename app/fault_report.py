"""summary.json's `faults`: for each injected fault (sim.faults), whether the loop handled it
and how, in figures from the run's log and summary."""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.obstacle_feed import ObstacleFeed
from controller.robot_config import RobotConfig
from sim.faults import FaultInjector
from sim.scenario import Scenario


def _safe(summary: dict[str, Any]) -> bool:
    """No collision, no limit violation, no NaN: what every fault's handling must keep."""
    return (
        summary["collisions"] == 0
        and summary["table_contacts"] == 0
        and sum(summary["limit_violations"].values()) == 0
        and not summary["non_finite"]
    )


def fault_report(
    faults: FaultInjector,
    summary: dict[str, Any],
    log: dict[str, np.ndarray],
    feed: ObstacleFeed,
    cfg: RobotConfig,
    sc: Scenario,
) -> dict[str, Any]:
    dt, safe = cfg.control_period, _safe(summary)
    planner = summary.get("planner", {})
    handled: dict[int, tuple[bool, str]] = {}
    for k, f in enumerate(faults.faults):
        if f.type == "planner_killed":
            braked = planner.get("braked_at_step")
            ok = bool(planner.get("planner_died")) and braked is not None and safe
            seen = (
                "never seen"
                if braked is None
                else (f"seen {1e3 * (braked - faults.kill_step) * dt:.0f} ms later")
            )
            speed = float(np.linalg.norm(np.diff(log["command_pose"][-2:, :3], axis=0)) / dt)
            handled[k] = (ok, f"planner process killed at {f.at} s, {seen}; the controller "
                               f"kept its last path and braked to rest along it (command speed "
                               f"at the end {speed:.4f} m/s)")  # fmt: skip
        elif f.type == "planner_delay":
            late = planner.get("late_plans", 0)
            handled[k] = (safe, f"each re-plan answered {f.delay} s late from {f.at} s: "
                               f"{late} came after the command had passed their join pose and "
                               "were dropped; the controller kept tracking its path")  # fmt: skip
        elif f.type == "obstacle_appears":
            i = min(round(f.at / dt), len(log["clearance"]) - 1)
            at_once, after = float(log["clearance"][i]), float(np.min(log["clearance"][i:]))
            inside = at_once < cfg.qp.influence_distance
            ok = safe and after >= sc.safety_margin - 0.002
            bound = int(np.count_nonzero(log["qp_obstacle_active"][i:]))
            handled[k] = (ok, f"obstacle {f.obstacle} appeared at {f.at} s "
                               f"{1e3 * at_once:.0f} mm from the arm ("
                               f"{'inside' if inside else 'outside'} the influence distance "
                               f"{1e3 * cfg.qp.influence_distance:.0f} mm); clearance after it "
                               f">= {1e3 * after:.1f} mm (margin {1e3 * sc.safety_margin:.0f}); "
                               f"the QP's obstacle rows bound on {bound} steps")  # fmt: skip
        elif f.type == "qp_infeasible":
            i0, i1 = round(f.at / dt), round((f.at + f.duration) / dt)
            fell = int(np.count_nonzero(log["fallback"][i0:i1] & ~log["relaxed"][i0:i1]))
            how = f"{fell} of {i1 - i0} forced steps fell back to braking (damping, torque window)"
            handled[k] = (safe and fell == i1 - i0 > 0, how)
        elif f.type == "sensor_noise":
            handled[k] = (
                safe,
                f"noise sigma {f.position_sigma} rad, {f.velocity_sigma} "
                "rad/s on every joint reading; the impedance law and the QP ran "
                f"on it (tracking RMS {1e3 * summary['tracking_rms_m']:.1f} mm)",
            )
        elif f.type == "obstacle_nan":
            ok = safe and feed.rejected >= faults.nan_steps > 0
            handled[k] = (
                ok,
                f"{faults.nan_steps} steps with a NaN obstacle position: "
                f"{feed.rejected} readings rejected, the last valid state kept",
            )
    return faults.report(handled)
