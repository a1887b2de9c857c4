"""What every shipped scenario must show in its summary, shared by the tests of
the scripted and the geodesic scenarios."""

from __future__ import annotations


def check_success(s: dict) -> None:
    """Goal within 1 cm and 5 degrees, no collision (with an obstacle or the table), clearance
    at least the margin minus 2 mm, no limit violation, no NaN, and `success` says so."""
    assert s["limit_violations"] == {"joint_position": 0, "joint_velocity": 0, "torque": 0}
    assert not s["non_finite"]
    assert s["collisions"] == 0 and s["table_contacts"] == 0
    if s["min_clearance_m"] is not None:
        assert s["min_clearance_m"] >= s["safety_margin_m"] - 0.002
    assert s["goal_position_error_m"] <= 0.01
    assert s["goal_orientation_error_deg"] <= 5.0
    assert s["success"]
