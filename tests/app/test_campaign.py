"""A small scenario campaign (fixed seeds) holds the campaign's invariants: no run past a joint or
torque limit by the controller's own torque, no collision and the margin kept (less 2 mm) in every
run whose obstacles are static or within the guaranteed speed, the goal reached in the transient
runs; every drawn scenario is a valid scenario file; a run is the same through Ray."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml

from app import campaign
from app.campaign_cli import campaign_main
from app.campaign_run import STOP_REASONS
from app.job_pool import run_ray
from sim.scenario import load_scenario

pytestmark = pytest.mark.xdist_group("campaign")  # one worker: the campaign fills both cores

# skill: (runs, campaign seed); the draws hold 7 + 1 transient runs (the floor of
# test_transient_runs_reach_the_goal), counted from the draws alone, before any run
RUNS = {"grasp": (24, 101), "pour": (8, 102)}


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory) -> dict[str, tuple[dict, list[dict], Path]]:
    out = {}
    for skill, (runs, seed) in RUNS.items():
        folder = tmp_path_factory.mktemp(f"campaign-{skill}")
        summary = campaign.run_campaign(campaign.skill_world(skill), runs, seed, folder,
                                        workers=2, progress=False)  # fmt: skip
        out[skill] = (summary, campaign.read_table(folder / "campaign.csv"), folder)
    return out


def test_no_run_breaks_a_hard_limit(small_campaign):
    for summary, rows, _ in small_campaign.values():
        assert summary["limit_violation_runs"] == 0, [r["name"] for r in rows
                                                      if r["outcome"] == "limit_violation"]


def test_guaranteed_runs_keep_the_margin(small_campaign):
    for summary, rows, _ in small_campaign.values():
        bad = [(r["name"], r["min_clearance_m"], r["collisions"]) for r in rows
               if r["guaranteed"] and campaign._unsafe(r)]  # fmt: skip
        assert summary["guaranteed_unsafe_runs"] == 0, bad
        assert summary["guaranteed_runs"] >= 1


def test_transient_runs_reach_the_goal(small_campaign):
    rows = [r for _, rs, _ in small_campaign.values() for r in rs if r["outcome"] != "refused"]
    transient = [r for r in rows if r["liveness"] == "transient"]
    reached = sum(r["goal_reached"] for r in transient)
    assert len(transient) >= 8
    assert reached >= 0.95 * len(transient), [r["name"] for r in transient
                                              if not r["goal_reached"]]  # fmt: skip


def test_outputs_are_complete_and_every_scenario_replays(small_campaign):
    for skill, (summary, rows, folder) in small_campaign.items():
        runs = RUNS[skill][0]
        for key in ("runs", "guaranteed_runs", "guaranteed_unsafe_runs", "limit_violation_runs",
                    "transient_runs", "parked_runs", "goal_reached_transient",
                    "goal_reached_parked", "goal_free_transient_runs",
                    "goal_reached_transient_goal_free", "goal_arrived_transient",
                    "goal_arrived_parked", "goal_arrived_transient_goal_free",
                    "goal_free_parked_runs", "goal_arrived_parked_goal_free"):  # fmt: skip
            assert key in summary
        assert summary["runs"] == runs == len(rows)
        assert json.loads((folder / "campaign.json").read_text()) == summary
        assert (folder / "campaign.png").stat().st_size > 10_000
        with open(folder / "campaign.csv", newline="") as f:
            assert len(list(csv.DictReader(f))) == runs
        for r in rows:
            sc = load_scenario(r["scenario"])  # a valid scenario file
            assert sc.name == r["name"] and 0 <= len(sc.obstacles) <= 4
            assert (folder / "runs" / r["name"] / "summary.json").is_file()
            if r["outcome"] != "refused":  # a reason for every run that stopped short
                assert (r["stop_reason"] == "") == r["goal_reached"], r["name"]
                assert r["stop_reason"] in ("", *STOP_REASONS), r["stop_reason"]
                assert isinstance(r["goal_occupied"], bool)
                # a run at the goal at its end arrived there; one pushed off it arrived too
                if r["goal_reached"] or r["stop_reason"] == "pushed_off":
                    assert r["goal_arrived_s"] is not None, r["name"]
        free = [r for r in rows if r["outcome"] != "refused" and r["liveness"] == "transient"
                and not r["goal_occupied"]]  # fmt: skip
        assert summary["goal_free_transient_runs"] == len(free)
        free_parked = [r for r in rows if r["outcome"] != "refused" and r["liveness"] == "parked"
                       and not r["goal_occupied"]]  # fmt: skip
        assert summary["goal_free_parked_runs"] == len(free_parked)
        stopped = sum(summary["stopped_transient"].values()) + sum(
            summary["stopped_parked"].values())
        assert stopped == sum(not r["goal_reached"] for r in rows if r["outcome"] != "refused")
    pour = small_campaign["pour"][1]
    starts = {yaml.safe_load(Path(r["scenario"]).read_text())["path"]["goal"]["group"]
              for r in pour}  # fmt: skip
    assert len(starts) >= 2  # the pour pairs cycle through the groups
    # the robot configuration every run used is the campaign's snapshot, written beside it
    from controller.robot_config import load_robot_config

    for _, _, folder in small_campaign.values():
        assert load_robot_config(folder / "robot.yaml") == load_robot_config()


def test_a_run_through_ray_is_the_same_run(small_campaign, tmp_path):
    """Two scenarios through a local Ray cluster of 2 CPUs give the rows of the local runs."""
    rows = small_campaign["grasp"][1]
    jobs = campaign.draw_campaign(campaign.skill_world("grasp"), 2, RUNS["grasp"][1], tmp_path)
    got = sorted(run_ray(campaign.job_row, jobs, "local", str(tmp_path), num_cpus=2),
                 key=lambda r: r["index"])  # fmt: skip
    for r, ref in zip(got, rows[:2], strict=True):
        for key in ("outcome", "min_clearance_m", "goal_error_m", "qp_fallbacks", "collisions"):
            assert r[key] == ref[key], key


def test_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys):
    assert campaign_main(["--skill", "nope", "--runs", "2", "--out", str(tmp_path / "a")]) == 2
    assert "no shipped skill 'nope'" in capsys.readouterr().err
    assert campaign_main(["--skill", "grasp", "--runs", "0", "--out", str(tmp_path / "b")]) == 2
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "x").write_text("")
    assert campaign_main(["--skill", "grasp", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "--runs: must be at least 1" in err and "is not empty" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_the_arm_outpaced_only_where_no_joint_takes_the_links_away(robot_cfg, panda):
    """A sphere driven at the base at 0.1 m/s closes on it whatever the joints do (a negative
    retreat speed); the same sphere driven at the forearm from the side leaves the arm room to
    retreat, and a static one always does, but not with a static sphere on the forearm's other
    side: the link is squeezed between the two, escaping each alone."""
    import numpy as np

    from app.campaign_run import near_rows, retreat_speed, sphere_pairs
    from controller.dynamics import RobotDynamics
    from controller.link_distances import LinkDistances

    dyn, ld = RobotDynamics(panda), LinkDistances(panda, robot_cfg.capsules)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    ld.place(dyn)
    dq_max = 0.9 * np.array(robot_cfg.velocity_limit)
    links = [c.link for c in robot_cfg.capsules]

    def rows(link: str, speed: float, side_sign: float = 1.0):
        k = links.index(link)
        mid = 0.5 * (ld.a_world[k] + ld.b_world[k])
        side = np.cross(ld.b_world[k] - ld.a_world[k], [0.0, 0.0, 1.0])
        side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([1.0, 0, 0])
        side = side_sign * side
        centre = mid + side * (ld.radius[k] + 0.04 + 0.04)  # a 4 cm sphere, 4 cm off the surface
        return near_rows(dyn, ld, sphere_pairs(ld, centre, 0.04), -side * speed, 0.03)

    def towards(*spheres) -> float:
        both = [rows(*s) for s in spheres]
        return retreat_speed(np.vstack([g for g, _ in both]), np.concatenate([a for _, a in both]),
                             dq_max)  # fmt: skip

    assert towards(("panda_link0", 0.1)) < -0.05
    assert towards(("panda_link4", 0.1)) > 0.1
    assert towards(("panda_link0", 0.0)) >= -1e-9 and towards(("panda_link4", 0.0)) > 0.0
    assert towards(("panda_link4", 0.1), ("panda_link4", 0.0, -1.0)) < -0.02


def test_an_interrupted_campaign_keeps_its_finished_runs(tmp_path):
    """The table is on disk as each run finishes (a lost session keeps it); Ctrl-C writes the
    finished runs' table, summary and figure, cancels the rest and says how far it got."""
    import json

    seen = []

    def stop(row: dict) -> None:
        seen.append(len(campaign.read_table(tmp_path / "campaign.csv")))
        raise KeyboardInterrupt

    with pytest.raises(campaign.CampaignInterruptedError, match="after 1 of 3 runs"):
        campaign.run_campaign(campaign.skill_world("grasp"), 3, 103, tmp_path, workers=2,
                              progress=False, on_row=stop)  # fmt: skip
    assert seen == [1]
    summary = json.loads((tmp_path / "campaign.json").read_text())
    assert summary["interrupted"] and summary["runs"] == 1 and summary["runs_drawn"] == 3
    assert len(campaign.read_table(tmp_path / "campaign.csv")) == 1
    assert (tmp_path / "campaign.png").is_file()


def test_a_sphere_near_the_path_for_half_the_run_parks_on_it():
    """Parked: at rest near the path, or near it for half of the run or more (an oscillation
    about a point on it); transient: near it for less (a sweep through it)."""
    import numpy as np

    from app.campaign_run import liveness_class
    from sim.scenario import Scenario

    path = np.c_[np.linspace(0.3, 0.6, 31), np.zeros(31), np.full(31, 0.3)]
    times = np.arange(0.0, 10.0, 0.001)

    def classed(motion: dict, x: np.ndarray) -> str:
        sc = Scenario.model_validate({
            "name": "t", "duration": 10.0, "safety_margin": 0.03, "skill": "grasp",
            "path": {"type": "geodesic", "start": {"demo": 0, "at": "start"},
                     "goal": {"demo": 0, "at": "end"}},
            "obstacles": [{"radius": 0.04, "motion": motion}]})  # fmt: skip
        positions = np.c_[np.full_like(x, 0.45), x, np.full_like(x, 0.3)][:, None, :]
        return liveness_class(sc, path, positions)

    here = {"type": "static", "position": [0.45, 0.0, 0.3]}
    away = {"type": "static", "position": [0.45, 0.5, 0.3]}
    reach = 0.04 + 0.03 + 0.05
    # y(t) sweeps 0.4 m either side of the path: near it where |y| <= reach
    swing = 0.4 * np.sin(2 * np.pi * times / 10.0)
    near = float(np.mean(np.abs(swing) <= reach))
    assert near < 0.5 and classed(away, swing) == "transient"
    assert classed(away, 0.15 * np.sin(2 * np.pi * times / 10.0)) == "parked"  # near 60% of it
    assert classed(here, np.full_like(times, 0.5)) == "parked"  # comes to rest on the path


def test_a_sphere_at_rest_by_the_forearms_way_parks_on_the_motion(robot_cfg):
    """A sphere that comes to rest beside the forearm, far from the hand's path, is parked
    given the arm's sweep (its surface within margin + PARKED_NEAR of the link's), transient
    without it, and transient with it a few centimetres farther out."""
    import numpy as np

    from app.campaign_run import PARKED_NEAR, liveness_class, swept_capsules, swept_gap
    from controller.dynamics import RobotDynamics
    from controller.link_distances import LinkDistances
    from controller.robot_model import build_robot_model
    from sim.scenario import Scenario

    posture = np.array(robot_cfg.impedance.posture)
    panda = build_robot_model(robot_cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, robot_cfg.capsules)
    dyn.update(posture, np.zeros(7))
    ld.place(dyn)
    tcp = dyn.tcp_position.copy()
    k = ld.labels.index("panda_link4")
    mid = 0.5 * (ld.a_world[k] + ld.b_world[k])
    margin, r = 0.03, 0.04
    sweep = swept_capsules(robot_cfg, np.vstack([posture, posture]))
    axis = (ld.b_world[k] - ld.a_world[k]) / np.linalg.norm(ld.b_world[k] - ld.a_world[k])
    u = np.cross(axis, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    ways = [np.cos(a) * u + np.sin(a) * np.cross(axis, u) for a in np.linspace(0, 2 * np.pi, 24)]
    # square to the link, the way that leaves the other links (and the hand) farthest
    out = max(ways, key=lambda w: float(swept_gap(sweep, (mid + 0.2 * w)[None])[0]))

    def classed(gap: float, swept) -> str:
        centre = mid + out * (ld.radius[k] + r + gap)
        assert np.linalg.norm(centre - tcp) > r + margin + PARKED_NEAR  # far from the hand
        sc = Scenario.model_validate({
            "name": "t", "duration": 10.0, "safety_margin": margin, "skill": "grasp",
            "path": {"type": "geodesic", "start": {"demo": 0, "at": "start"},
                     "goal": {"demo": 0, "at": "end"}},
            "obstacles": [{"radius": r, "motion": {"type": "static",
                                                   "position": centre.tolist()}}]})  # fmt: skip
        return liveness_class(sc, tcp[None], None, swept)

    near, far = margin + 0.5 * PARKED_NEAR, margin + PARKED_NEAR + 0.02
    assert classed(near, sweep) == "parked"
    assert classed(near, None) == "transient"
    assert classed(far, sweep) == "transient"


def test_the_sweep_follows_the_free_motion_from_the_start_configuration():
    """A draw's `free_sweep` starts at the start's configuration and puts the TCP on the free
    path's poses, its last configuration at the path's end."""
    import numpy as np

    from app.scenario_draw import SWEEP_SAMPLES, draw_scenario
    from controller.dynamics import RobotDynamics

    world = campaign.skill_world("grasp")
    _, drawn = draw_scenario(world, 5, 0)
    sweep, path = np.array(drawn["free_sweep"]), np.array(drawn["free_path"])
    assert sweep.shape == (SWEEP_SAMPLES, 7)
    dyn = RobotDynamics(world.panda)
    tcp = []
    for q in sweep:
        dyn.update(q, np.zeros(7))
        tcp.append(dyn.tcp_position.copy())
    gaps = np.min(np.linalg.norm(np.array(tcp)[:, None] - path[None], axis=2), axis=1)
    assert gaps[1:].max() < 1e-3, gaps  # the start pose is the scenario's, a few mm off the path
    assert np.linalg.norm(tcp[-1] - path[-1]) < 1e-3


def test_a_run_that_stops_short_says_why(robot_cfg):
    """Touched first, then a goal a sphere occupied at the end, then a goal the arm had reached
    and was pushed off, then a joint locked at its limit, then held (walled off when most
    re-plans ran through the sphere), else slowed."""
    import numpy as np

    from app.campaign_run import stop_reason

    posture = np.array(robot_cfg.impedance.posture)
    at_limit = posture.copy()
    at_limit[1] = robot_cfg.position_max[1] - robot_cfg.qp.joint_limit_margin

    def why(q, touched=0, active=0, soft=0, occupied=False, arrived=False):
        s = {"collisions": touched, "table_contacts": 0,
             "control": {"steps": 100, "qp_obstacle_active_steps": active},
             "planner": {"hard": 10 - soft, "soft_only": soft}}  # fmt: skip
        return stop_reason(s, {"q": q[None]}, robot_cfg, occupied, arrived)

    assert why(posture, touched=1, active=90, occupied=True) == "touched"
    assert why(at_limit, active=90, occupied=True, arrived=True) == "goal_occupied"
    assert why(at_limit, active=90, arrived=True) == "pushed_off"
    assert why(at_limit, active=90) == "joint_limit"
    assert why(posture, active=90, soft=8) == "walled_off"
    assert why(posture, active=90, soft=2) == "held"
    assert why(posture, active=30, soft=8) == "slowed"


def test_an_arm_pushed_off_its_branch_is_told_from_one_at_a_limit(robot_cfg):
    """pour_s52_r0016 of the campaign: a sphere crossing at 0.94 m/s came to rest beside the
    elbow, which swung joint 1 from -0.3 to its limit while the TCP kept to the path; the arm
    ended locked at joints 1 and 5, 43 mm short, the sphere 12 cm away. From there IK finds no
    goal configuration within the joint bounds, from the start it does: `off_branch`. The same
    lock with the arm where IK from it does reach the goal stays `joint_limit`."""
    import numpy as np

    from app.campaign_run import reaches_goal_from, stop_reason

    first = np.array([0.005685, 0.960594, 0.115380, -1.498986, 1.563360, 1.697679, -1.679867])
    last = np.array([-2.8473, -1.592731, 1.637942, -2.497247, 2.8473, 0.197999, 0.740493])
    goal = np.array([0.356476, -0.301619, 0.263193, 0.693805, -0.618862, 0.343395, -0.133132])
    assert reaches_goal_from(first, goal, robot_cfg)
    assert not reaches_goal_from(last, goal, robot_cfg)
    s = {"collisions": 0, "table_contacts": 0, "control": {"steps": 100,
         "qp_obstacle_active_steps": 0}, "planner": {"hard": 10, "soft_only": 0}}  # fmt: skip
    assert stop_reason(s, {"q": np.stack([first, last])}, robot_cfg, False, False, goal) == (
        "off_branch")
    assert stop_reason(s, {"q": np.stack([first, last])}, robot_cfg, False, False) == "joint_limit"
    locked = first.copy()
    locked[4] = robot_cfg.position_max[4] - robot_cfg.qp.joint_limit_margin
    assert reaches_goal_from(locked, goal, robot_cfg)
    assert stop_reason(s, {"q": np.stack([first, locked])}, robot_cfg, False, False, goal) == (
        "joint_limit")


def test_held_at_names_the_link_a_sphere_holds_at_the_end(robot_cfg):
    """A sphere just beyond the margin of the hand at the last step holds the hand; the same
    sphere a centimetre and more farther out, or no sphere, holds nothing."""
    import numpy as np

    from app.campaign_run import HELD_AT_SLACK, held_at
    from controller.dynamics import RobotDynamics
    from controller.link_distances import LinkDistances
    from controller.robot_model import build_robot_model

    posture = np.array(robot_cfg.impedance.posture)
    panda = build_robot_model(robot_cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, robot_cfg.capsules)
    dyn.update(posture, np.zeros(7))
    ld.place(dyn)
    hand = ld.labels.index("panda_hand")
    mid = 0.5 * (ld.a_world[hand] + ld.b_world[hand])
    axis = ld.b_world[hand] - ld.a_world[hand]
    out = np.cross(axis, [0.0, 0.0, 1.0])  # level, square to the hand (which hangs down),
    out /= np.linalg.norm(out)  # on the side away from the forearm
    forearm = ld.labels.index("panda_link5")
    if np.dot(out, mid - 0.5 * (ld.a_world[forearm] + ld.b_world[forearm])) < 0:
        out = -out
    margin, r = 0.03, 0.04

    def log(gap):
        centre = mid + out * (ld.radius[hand] + r + gap)
        return {"q": np.vstack([np.zeros(7), posture]),
                "obstacle_position": np.stack([[mid + 1.0], [centre]]),
                "obstacle_radius": np.array([r])}  # fmt: skip

    assert held_at(log(margin + 0.5 * HELD_AT_SLACK), robot_cfg, margin) == "panda_hand"
    assert held_at(log(margin + 2.0 * HELD_AT_SLACK), robot_cfg, margin) == ""
    empty = {"q": posture[None], "obstacle_position": np.zeros((1, 0, 3)),
             "obstacle_radius": np.zeros(0)}  # fmt: skip
    assert held_at(empty, robot_cfg, margin) == ""


def test_a_goal_is_occupied_when_a_sphere_nears_the_arm_there_at_the_end(robot_cfg):
    """A sphere within the margin of the elbow at the goal at the run's end occupies it; one
    outside the margin, or gone before the end (the arm may arrive after it left), does not;
    nor does one that only the branch the arm ended in meets, when the branch it started in
    holds the elbow clear of it."""
    import numpy as np

    from app.campaign_run import goal_occupied, sphere_pairs
    from controller.dynamics import RobotDynamics
    from controller.ik import solve_ik
    from controller.link_distances import LinkDistances
    from controller.robot_model import build_robot_model

    posture = np.array(robot_cfg.impedance.posture)
    panda = build_robot_model(robot_cfg)
    dyn, ld = RobotDynamics(panda), LinkDistances(panda, robot_cfg.capsules)
    k = ld.labels.index("panda_link4")

    def elbow(q):
        dyn.update(q, np.zeros(7))
        ld.place(dyn)
        return 0.5 * (ld.a_world[k] + ld.b_world[k])

    here = elbow(posture)
    goal = dyn.tcp_pose
    # the same goal with the elbow swung aside (a seed that turns joints 1, 3 and 5)
    lo, hi = np.array(robot_cfg.position_min), np.array(robot_cfg.position_max)
    seed = posture + np.array([0.8, 0.0, -1.2, 0.0, 0.0, 0.0, 0.0])
    other = solve_ik(panda, goal[:3], dyn.tcp_rotation.copy(), seed, lo, hi)
    away = here - elbow(other)
    assert np.linalg.norm(away) > 0.06
    away /= np.linalg.norm(away)
    times = np.arange(0.0, 3.0, 0.001)

    def placed(gap):
        """A centre for the sphere (radius 3 cm) `gap` off the arm's surface at the goal, on the
        line from the elbow on the side the other branch swings it away from."""
        elbow(posture)
        for t in np.arange(0.0, 0.3, 0.0005):
            if sphere_pairs(ld, here + t * away, 0.03)[0].min() >= gap:
                return here + t * away
        raise AssertionError("no placement")

    def occupied(gap, until=3.0, q0=posture):
        """The sphere `placed(gap)` until `until` s, 1 m above after; the run starts at q0 and
        ends at the posture."""
        at = placed(gap)
        pos = np.where((times < until)[:, None], at, at + [0.0, 0.0, 1.0])[:, None, :]
        q = np.repeat(posture[None], len(times), 0)
        q[0] = q0
        log = {"q": q, "time": times, "obstacle_position": pos,
               "obstacle_radius": np.array([0.03])}  # fmt: skip
        return goal_occupied(log, goal, robot_cfg, 0.03)

    assert occupied(0.01)  # within the 3 cm margin
    assert not occupied(0.01, until=2.99)  # gone 10 ms before the end
    assert not occupied(0.035)  # outside the margin
    at = placed(0.01)
    elbow(other)
    assert sphere_pairs(ld, at, 0.03)[0].min() > 0.03  # the other branch is clear of it
    assert not occupied(0.01, q0=other)  # so the start's branch holds the goal clear
