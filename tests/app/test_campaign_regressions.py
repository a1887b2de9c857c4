"""The campaign's worst runs, kept as regression scenarios (tests/data/campaign/*.yaml, each with
the seed its campaign ran it with): replayed in lock-step, none goes past a joint or torque
limit by the controller's own torque or sends a non-finite torque, and one whose spheres are
static or within the guaranteed speed keeps the margin (less 2 mm)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from app.campaign import GUARANTEED_SPEED, UNSAFE_SLACK
from app.campaign_run import run_one

SCENARIOS = sorted((Path(__file__).parents[1] / "data" / "campaign").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.stem)
def test_a_worst_run_keeps_the_hard_limits(scenario):
    seed = int(re.search(r"_r(\d+)$", scenario.stem).group(1))  # the campaign's seed: its index
    row = run_one(str(scenario), seed, None, None, GUARANTEED_SPEED)
    print(f"\n{scenario.stem}: {row['outcome']}, clearance {row['min_clearance_m']}, "
          f"limit steps {row['position_limit_steps']}/{row['velocity_limit_steps']}/"
          f"{row['torque_limit_steps']} ({row['limit_steps_after_contact']} after contact), "
          f"fallbacks {row['qp_fallbacks']}")  # fmt: skip
    assert row["outcome"] != "limit_violation", row
    if row["guaranteed"]:
        assert row["collisions"] == 0 and row["table_contacts"] == 0, row
        assert row["min_clearance_m"] >= row["safety_margin_m"] - UNSAFE_SLACK, row


@pytest.mark.slow
def test_a_detour_round_a_circling_sphere_is_given_up_once_the_sphere_has_gone():
    """grasp_s71_r0160 (tests/data/liveness/): a sphere circling at 0.17 m/s (within the
    guaranteed speed) near the goal. Planned round wherever the sphere was and kept while clear,
    the detour (0.65 m for a 0.19 m way, with the obstacle bump as wide as the sphere) left the
    arm crawling round it and it never came to the goal; with keep-outs that go stale it
    arrives, and keeps the margin. (With the narrower bump of model.obstacle_width the detour is
    short enough that the arm arrives without the rule too.)"""
    scenario = Path(__file__).parents[1] / "data" / "liveness" / "grasp_s71_r0160.yaml"
    row = run_one(str(scenario), 160, None, None, GUARANTEED_SPEED)
    assert row["guaranteed"] and row["collisions"] == 0, row
    assert row["min_clearance_m"] >= row["safety_margin_m"] - UNSAFE_SLACK, row
    assert row["goal_arrived_s"] is not None, row
