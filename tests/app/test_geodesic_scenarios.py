"""The shipped geodesic scenarios, lock-step on the MuJoCo Panda with the shipped skills:
each succeeds for seeds 0-4 (goal within 1 cm and 5 degrees, no collision, clearance at least the
margin minus 2 mm, no limit violation, no NaN); pour_free for all 9 (can, cup) pairs; and the
learned skill's obstacle metric against the straight pose interpolation with the same QP."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from app.model_cli import PRETRAINED_DIR
from app.run_scenario import run_scenario
from model.dataset import load_dataset
from sim.scenario import SCENARIO_DIR, GeodesicPath, load_scenario, with_groups
from tests.app.scenario_checks import check_success

GEODESIC = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")
                  if isinstance(load_scenario(p.stem).path, GeodesicPath))  # fmt: skip
WITH_OBSTACLES = [n for n in GEODESIC if load_scenario(n).obstacles]
REQUIRED = {"grasp_free", "grasp_static_obstacle", "grasp_moving_obstacle", "pour_free",
            "pour_hybrid", "pour_dynamic", "obstacle_rush", "elbow_obstacle"}  # fmt: skip


def test_the_required_scenarios_ship():
    missing = sorted(REQUIRED - set(GEODESIC))
    print(f"\ngeodesic scenarios: {GEODESIC}; not yet shipped: {missing}")
    assert not missing


@pytest.mark.slow
@pytest.mark.parametrize("name", WITH_OBSTACLES)
@pytest.mark.parametrize("seed", range(5))
def test_scenario_with_obstacles_succeeds(robot_cfg, name, seed):
    s = run_scenario(load_scenario(name), robot_cfg, seed, progress=False).summary
    p = s["planner"]
    print(f"\n{name} seed {seed}: goal {1e3 * s['goal_position_error_m']:.1f} mm, clearance "
          f"{s['min_clearance_m']:.3f} m, replans {p['replans']} (hard {p['hard']}, soft "
          f"{p['soft_only']}), qp fallbacks {s['control']['qp_fallbacks']}")  # fmt: skip
    check_success(s)


@pytest.mark.slow
@pytest.mark.parametrize("pair", [(i, j) for i in range(3) for j in range(3)])
def test_pour_free_every_can_to_every_cup(robot_cfg, pair):
    """No obstacles, so the seed changes nothing: one run per pair."""
    sc = with_groups(load_scenario("pour_free"), *pair)
    check_success(run_scenario(sc, robot_cfg, 0, progress=False).summary)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in GEODESIC if n not in WITH_OBSTACLES + ["pour_free"]])
def test_free_scenario_succeeds(robot_cfg, name):
    check_success(run_scenario(load_scenario(name), robot_cfg, 0, progress=False).summary)


@pytest.mark.slow
@pytest.mark.skipif("pour_hybrid" not in GEODESIC, reason="pour_hybrid not shipped yet")
def test_pour_hybrid_passes_through_a_third_group(robot_cfg):
    """Paper Fig. 6: starts in one group's data, ends in another's and passes through a third."""
    sc = load_scenario("pour_hybrid")
    res = run_scenario(sc, robot_cfg, 0, progress=False)
    check_success(res.summary)
    ds = load_dataset(PRETRAINED_DIR / "pour.npz")
    path = res.log["tcp_pose"][:, :3]
    near = {g: cKDTree(ds.position[ds.group == g]).query(path)[0] for g in np.unique(ds.group)}
    first = min(near, key=lambda g: near[g][0])
    last = min(near, key=lambda g: near[g][-1])
    others = [g for g in near if g not in (first, last)]
    print(f"\npour_hybrid: starts in group {first}, ends in group {last}; nearest approach to "
          f"the others {[round(1e3 * near[g].min(), 1) for g in others]} mm")  # fmt: skip
    assert first != last
    assert any(near[g].min() < 0.03 for g in others)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_without_the_obstacle_metric_the_qp_holds_the_arm_back_far_more(robot_cfg, seed):
    """What the learned skill's obstacle metric adds: the straight pose interpolation
    from the same start to the same goal, with the same QP, either fails or has the QP's
    obstacle barrier bind (hold the arm back) at many times more control steps. The geodesic is
    re-planned at every move of the sphere (keep_clear off), so that the metric bends it all
    along; by default a path still clear of the keep-out is kept, and the QP binds more often
    (docs/benchmarks.md)."""
    sc = load_scenario("grasp_moving_obstacle")
    runs = {}
    for metric in (True, False):
        path = sc.path.model_copy(update={"obstacle_metric": metric, "keep_clear": False})
        runs[metric] = run_scenario(sc.model_copy(update={"path": path}), robot_cfg, seed,
                                    progress=False).summary  # fmt: skip
    for metric, s in runs.items():
        print(f"\n{'geodesic' if metric else 'straight'} seed {seed}: success {s['success']}, "
              f"QP barrier bound at {s['control']['qp_obstacle_active_steps']} steps, braked "
              f"{s['control']['qp_fallbacks']}, clearance {1e3 * s['min_clearance_m']:.1f} mm, "
              f"tracking RMS {1e3 * s['tracking_rms_m']:.1f} mm", end="")  # fmt: skip
    geo, straight = runs[True], runs[False]
    check_success(geo)
    bound = geo["control"]["qp_obstacle_active_steps"]
    assert (not straight["success"]
            or straight["control"]["qp_obstacle_active_steps"] >= 5 * max(bound, 50))  # fmt: skip
