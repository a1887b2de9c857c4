"""Re-planning on the shipped grasp skill (real planner, real paths): the first path starts and
ends exactly at the poses asked for, a re-plan is joined onto the tracked path without a jump in
pose or direction, and moving obstacles bend the new path."""

from __future__ import annotations

import numpy as np
import pytest

from app.model_cli import PRETRAINED_DIR
from controller.quaternion import quat_angle, quat_conjugate, quat_multiply, quat_to_rotvec
from controller.robot_config import load_robot_config
from geometry.spheres import Spheres
from model.checkpoint import load_checkpoint
from model.dataset import load_dataset
from planner.geodesic import GeodesicPlanner
from planner.graph_search import warm_up
from planner.latent_graph import LatentGraph
from planner.numpy_vae import NumpyVAE
from replanning.replanner import Replanner, ReplanSettings, fade, rotation_between


@pytest.fixture(scope="module")
def grasp():
    warm_up()
    vae = NumpyVAE(load_checkpoint(PRETRAINED_DIR / "grasp.pt")[0])
    planner = GeodesicPlanner(vae, LatentGraph(vae), samples=200, mirror=LatentGraph(vae, half=-1))
    ds = load_dataset(PRETRAINED_DIR / "grasp.npz")
    r = ds.demo_slices()[0]
    start = np.r_[ds.position[r[0]], ds.orientation[r[0]]]
    goal = np.r_[ds.position[r[-1]], ds.orientation[r[-1]]]
    return planner, start, goal, load_robot_config().timing


def obstacle(centre, radius=0.04) -> Spheres:
    z = np.zeros((1, 3))
    return Spheres(np.array([centre], dtype=float), z, z.copy(), np.array([radius]))


def pose(path, s):
    return np.concatenate(path.evaluate(s)[:2])


def test_fade_is_a_flat_step():
    u = np.linspace(-0.5, 1.5, 201)
    f = fade(u)
    assert f[0] == 0 and f[-1] == 1 and np.all(np.diff(f) >= 0)
    assert fade(np.array([0.5]))[0] == pytest.approx(0.5)


def test_rotation_between_is_the_numpy_composition_to_the_last_bit():
    rng = np.random.default_rng(0)
    for trial in range(3000):
        a = rng.normal(size=4)
        a /= np.linalg.norm(a)
        near = a + rng.normal(size=4) * 10.0 ** rng.uniform(-12, 0)
        b = near if trial % 2 else rng.normal(size=4)
        b = -a if trial % 7 == 0 else b / np.linalg.norm(b)
        aligned = b if np.sum(b * a) >= 0 else -b
        expected = quat_to_rotvec(quat_multiply(aligned, quat_conjugate(a)))
        assert np.array_equal(rotation_between(a, b), expected), trial


def test_first_path_starts_and_ends_at_the_poses(grasp):
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits)
    path = rp.first_path(start, Spheres.empty())
    for s, want in ((0.0, start), (path.length, goal)):
        got = pose(path, s)
        assert np.linalg.norm(got[:3] - want[:3]) < 1e-6
        assert quat_angle(got[3:], want[3:]) < 1e-6
    # the geodesic itself ends a few mm off (reconstruction error): that is what was blended
    off = np.linalg.norm(rp.geodesic.position[-1] - goal[:3])
    assert 1e-4 < off < 0.02
    assert rp.stats.replans == 1 and rp.stats.failed == 0


def test_the_first_path_is_refined_by_its_own_steps_and_re_plans_by_the_planners(grasp,
                                                                                 monkeypatch):
    """refine_first refines the path a motion sets out on (as a scenario's `path.refine_first`),
    while re-plans keep the planner's own refine_iterations (here 0: the graph's smoothed path,
    as a scenario's re-plans by default)."""
    planner, start, goal, limits = grasp
    monkeypatch.setattr(planner, "refine_iterations", 0)
    planner.set_obstacles()
    unrefined = planner.plan(start, goal, warn=False)
    refined = planner.plan(start, goal, warn=False, refine=10)
    assert not np.array_equal(unrefined.latent, refined.latent)
    assert refined.length < unrefined.length
    rp = Replanner(planner, goal, limits, ReplanSettings(inflate=0.05, refine_first=10))
    old = rp.first_path(start, Spheres.empty())
    assert np.array_equal(rp.geodesic.latent, refined.latent)
    refines = []  # the refinement's calls, on either half-plane's graph
    for g in planner.graphs:
        monkeypatch.setattr(g, "refine", lambda *a, real=g.refine, **k: refines.append(1)
                            or real(*a, **k))  # fmt: skip
    new = rp.replan(0.25 * old.length, 0.1, obstacle(pose(old, 0.6 * old.length)[:3]))
    assert new is not None and not refines
    with pytest.raises(ValueError, match="refine must be non-negative"):
        planner.plan(start, goal, refine=-1)


def test_replan_joins_without_a_jump_and_bends_around_the_obstacle(grasp):
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits, ReplanSettings(inflate=0.05))
    old = rp.first_path(start, Spheres.empty())
    s_now = 0.25 * old.length
    here = pose(old, s_now)
    # an obstacle just beside the old path, well ahead of the command
    ahead = pose(old, 0.6 * old.length)[:3]
    side = np.cross(old.evaluate(0.6 * old.length, 1.0)[2], [0.0, 0.0, 1.0])
    centre = ahead + 0.03 * side / np.linalg.norm(side)
    new = rp.replan(s_now, 0.1, obstacle(centre))
    assert new is not None and rp.path is new
    # the same pose where the command is, and the same direction (no kink at the join)
    assert np.linalg.norm(pose(new, 0.0)[:3] - here[:3]) < 1e-4
    assert quat_angle(pose(new, 0.0)[3:], here[3:]) < 1e-3
    t_old, t_new = old.evaluate(s_now, 1.0)[2], new.evaluate(0.0, 1.0)[2]
    cos = t_old @ t_new / (np.linalg.norm(t_old) * np.linalg.norm(t_new))
    assert cos > 0.99
    # and the same velocity per unit s_dot, linear and angular (the timing keeps s_dot at a
    # switch, so a change here is a jump in the commanded velocity: 8% of it, with a free end)
    v_old = np.concatenate(old.evaluate(s_now, 1.0)[2:4])
    v_new = np.concatenate(new.evaluate(0.0, 1.0)[2:4])
    change = np.linalg.norm(v_new - v_old) / np.linalg.norm(v_old)
    print(f"\nvelocity change at the join: {change:.2e}")  # 3.4e-2 with a free end
    assert change <= 1e-6
    # it still ends at the goal, and passes the obstacle farther than the old path did
    assert np.linalg.norm(pose(new, new.length)[:3] - goal[:3]) < 1e-6
    s_old = np.linspace(0, old.length, 400)
    s_new = np.linspace(0, new.length, 400)
    d_old = min(np.linalg.norm(pose(old, s)[:3] - centre) for s in s_old)
    d_new = min(np.linalg.norm(pose(new, s)[:3] - centre) for s in s_new)
    assert d_new > d_old + 0.01


def test_a_path_clear_of_every_sphere_is_kept_and_one_a_sphere_blocks_is_replanned(grasp):
    """A sphere that moved but keeps out of the tracked path's keep-out: no re-plan (counted as
    kept); the same sphere moved onto the path ahead: a new path, clear of it."""
    planner, start, goal, limits = grasp
    st = ReplanSettings()
    rp = Replanner(planner, goal, limits, st)
    old = rp.first_path(start, Spheres.empty())
    s_now = 0.2 * old.length
    ahead = pose(old, 0.6 * old.length)[:3]
    assert rp.replan(s_now, 0.1, obstacle(ahead + [0.0, 0.0, 0.4])) is None
    assert rp.stats.kept == 1 and rp.path is old
    blocking = obstacle(ahead)
    assert not rp.clear_ahead(s_now, blocking)
    new = rp.replan(s_now, 0.1, blocking)
    assert new is not None and rp.path is new and rp.stats.kept == 1


def moving(centre, velocity, radius=0.04) -> Spheres:
    obs = obstacle(centre, radius)
    obs.velocity[0] = velocity
    return obs


def test_a_moving_sphere_far_ahead_is_planned_round_only_within_its_horizon(grasp):
    """A sphere on the path ahead that moves its planner radius R before the command, at top
    speed V, gets to it (horizon R V / v shorter than the way there) neither makes the tracked
    path be re-planned nor enters a plan; the same sphere slow enough to be still there when
    the arm arrives does both; with `horizon` off, so does the fast one."""
    planner, start, goal, limits = grasp
    st = ReplanSettings()
    rp = Replanner(planner, goal, limits, st)
    old = rp.first_path(start, Spheres.empty())
    s_now = 0.05 * old.length
    here, ahead = pose(old, s_now)[:3], pose(old, 0.8 * old.length)[:3]
    radius = 0.04 + st.inflate
    gap = np.linalg.norm(ahead - here) - radius
    assert gap > 0.05  # the way there is long enough to tell the two speeds apart
    top = limits.max_linear_velocity
    fast = moving(ahead, [0.0, 4.0 * radius * top / gap, 0.0])  # horizon: a quarter of the gap
    slow = moving(ahead, [0.0, 0.25 * radius * top / gap, 0.0])  # four times the gap
    _, _, [reach] = rp.planned(fast)
    assert reach == pytest.approx(0.25 * gap)
    assert rp.near_spheres(here, fast)[0] == [] and rp.near_spheres(here, slow)[0] == [0]
    assert rp.replan(s_now, 0.1, fast) is None and rp.path is old and rp.stats.kept == 1
    assert not rp.clear_ahead(s_now, slow)
    assert rp.replan(s_now, 0.1, slow) is not None and rp.path is not old
    always = Replanner(planner, goal, limits, ReplanSettings(horizon=False))
    always.first_path(start, Spheres.empty())
    assert not always.clear_ahead(s_now, fast) and always.near_spheres(here, fast)[0] == [0]


def test_a_detour_is_replanned_once_its_sphere_has_moved_off(grasp):
    """A path bent round a slowly moving sphere is kept while the sphere stays near where it was
    planned round, and re-planned (not kept, though still clear) once it has moved by its planner
    radius: the way no longer needs the bend. With `horizon` off the detour is kept."""
    planner, start, goal, limits = grasp
    free = Replanner(planner, goal, limits).first_path(start, Spheres.empty())
    centre = pose(free, 0.3 * free.length)[:3]
    away = centre + [0.0, 0.0, 0.5]  # far above the way: it blocks nothing there
    for horizon in (True, False):
        rp = Replanner(planner, goal, limits, ReplanSettings(horizon=horizon))
        bent = rp.first_path(start, moving(centre, [0.0, 0.0, 0.01]))
        assert bent.length > free.length + 0.01  # it goes round the sphere
        radius = 0.04 + rp.settings.inflate
        assert not rp.shape_is_stale(moving(centre + [0.0, 0.0, 0.5 * radius], [0, 0, 0.01]))
        gone = moving(away, [0.0, 0.0, 0.01])
        assert rp.clear_ahead(0.0, gone) and rp.shape_is_stale(gone) == horizon
        new = rp.replan(0.05 * bent.length, 0.1, gone)
        if horizon:
            assert new is not None and rp.stats.kept == 0
            assert new.length < bent.length - 0.01  # the bend is gone
        else:
            assert new is None and rp.path is bent and rp.stats.kept == 1


def test_a_stale_detour_is_kept_when_the_replan_finds_no_shorter_way(grasp):
    """A path planned round a slow sphere that has since moved off (stale) but is still clear
    is re-planned, and replaced only by a shorter way: here two still spheres have come either
    side of the path, each clear of it by more than the keep-out's clearance but inside the
    graph's cut, so the cut closes the gate between them and the re-plan goes round both and is
    longer; the tracked path is kept and the sphere that moved is taken where it is now."""
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits)
    radius, clearance = 0.04 + rp.settings.inflate, rp.settings.clearance
    far = np.asarray(start[:3]) + [0.0, 0.0, 0.45]  # above the start: near, but in no way

    def state(centres, velocities) -> Spheres:
        z = np.zeros((len(centres), 3))
        return Spheres(np.array(centres, dtype=float), np.array(velocities, dtype=float),
                             z, np.full(len(centres), 0.04))  # fmt: skip

    path = rp.first_path(start, state([far], [[0.0, 0.0, 0.01]]))
    assert list(rp._shaped_by) == [0]
    a, b = pose(path, 0.45 * path.length)[:3], pose(path, 0.55 * path.length)[:3]
    side = np.cross(b - a, [0.0, 0.0, 1.0])
    side *= -1.0 / np.linalg.norm(side)
    middle = pose(path, 0.5 * path.length)[:3]
    gate = [middle + sign * side * (radius + 1.25 * clearance) for sign in (1.0, -1.0)]
    now = state([far + [0.0, 0.0, 1.5 * radius], *gate],
                [[0.0, 0.0, 0.01], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # fmt: skip
    s_now = 0.05 * path.length
    assert rp.shape_is_stale(now) and rp.clear_ahead(s_now, now)
    assert rp.replan(s_now, 0.1, now) is None and rp.path is path and rp.stats.kept == 1
    assert not rp.shape_is_stale(now)  # the moved sphere is now taken where it is


def test_no_replan_near_the_goal_or_for_still_obstacles(grasp):
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits)
    obs = obstacle([0.2, 0.5, 0.6])
    path = rp.first_path(start, obs)
    assert not rp.obstacles_moved(obs)
    assert rp.obstacles_moved(obstacle([0.2, 0.5, 0.61]))
    assert rp.replan(path.length - 0.01, 0.0, obs) is None


def test_obstacles_moved_is_numpys_norm_against_the_threshold(grasp):
    """The plain-float check answers as np.linalg.norm(now - last, axis=1) > moved does, also
    for moves within rounding of the threshold and for any one of several obstacles."""
    planner, _, goal, limits = grasp
    rp = Replanner(planner, goal, limits)
    moved = rp.settings.moved
    rng = np.random.default_rng(0)
    for trial in range(2000):
        k = 1 + trial % 4
        last = Spheres(rng.uniform(-1, 1, (k, 3)), np.zeros((k, 3)), np.zeros((k, 3)),
                             np.full(k, 0.04))  # fmt: skip
        rp.remember(last)
        u = rng.normal(size=(k, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        step = moved * (1.0 + rng.choice([-1e-15, 0.0, 1e-15, -0.5, 0.5], size=(k, 1)))
        now = Spheres(last.position + step * u, last.velocity, last.acceleration,
                            last.radius)  # fmt: skip
        expected = bool(np.any(np.linalg.norm(now.position - last.position, axis=1) > moved))
        assert rp.obstacles_moved(now) == expected, trial
    assert rp.obstacles_moved(obstacle([0.0, 0.0, 0.0]))  # another number of obstacles


def test_a_keep_out_holding_the_start_is_shrunk_and_the_path_still_goes_round(grasp):
    """An arm held in front of a sphere has its hand inside the sphere's keep-out: the hard plan
    from there used to be walled off, and the soft plan went straight through the sphere. The
    keep-out shrunk to leave the start out, the plan is hard and passes the sphere farther than
    the obstacle-free path does."""
    from planner.latent_graph import CUT_FACTOR
    from replanning.replanner import END_GAP, leaving_ends

    planner, start, goal, limits = grasp
    st = ReplanSettings()
    cut = CUT_FACTOR * st.clearance
    free = Replanner(planner, goal, limits, st).first_path(start, Spheres.empty())
    # a 4 cm sphere on the free path, 30% along it; the start moved to 9 cm of its centre
    centre = pose(free, 0.3 * free.length)[:3]
    towards = (start[:3] - centre) / np.linalg.norm(start[:3] - centre)
    held = np.r_[centre + 0.09 * towards, start[3:]]
    sp = Spheres.at_rest(centre, 0.04 + st.inflate)
    assert np.linalg.norm(held[:3] - centre) < sp.radius[0] + cut  # the start is inside
    shrunk = leaving_ends(sp, [held[:3], goal[:3]], cut)
    assert shrunk.radius[0] == pytest.approx(0.09 - cut - END_GAP)
    np.testing.assert_array_equal(shrunk.position, sp.position)
    far = Spheres.at_rest(centre + [0.0, 0.0, 0.5], sp.radius)
    assert leaving_ends(far, [held[:3], goal[:3]], cut).same_as(far)  # nothing near: unchanged

    rp = Replanner(planner, goal, limits, st)
    path = rp.first_path(held, obstacle(centre))
    assert rp.stats.hard == 1 and rp.stats.soft == 0
    s = np.linspace(0, path.length, 400)
    d_new = min(np.linalg.norm(pose(path, x)[:3] - centre) for x in s)
    s_free = np.linspace(0, free.length, 400)
    d_free = min(np.linalg.norm(pose(free, x)[:3] - centre) for x in s_free)
    print(f"\nclosest to the centre: {d_new * 1000:.0f} mm, free path {d_free * 1000:.0f} mm")
    assert d_new >= shrunk.radius and d_new > d_free + 0.02


def test_a_sphere_faster_than_plan_speed_is_left_to_the_safety_filter(grasp):
    """With `plan_speed` at the command's top speed, a sphere on the path ahead moving faster
    is not planned round (the path is kept); the same sphere at that speed or slower is; by
    default every sphere is."""
    planner, start, goal, limits = grasp
    top = limits.max_linear_velocity
    rp = Replanner(planner, goal, limits, ReplanSettings(plan_speed=top))
    old = rp.first_path(start, Spheres.empty())
    s_now = 0.2 * old.length
    ahead = pose(old, 0.6 * old.length)[:3]

    def moving(speed: float) -> Spheres:
        obs = obstacle(ahead)
        obs.velocity[0] = [0.0, speed, 0.0]
        return obs

    assert [len(rp.spheres(moving(v))) for v in (0.0, top, 1.01 * top, 4 * top)] == [1, 1, 0, 0]
    assert rp.replan(s_now, 0.1, moving(2.0 * top)) is None and rp.path is old
    assert rp.stats.kept == 1
    new = rp.replan(s_now, 0.1, moving(0.5 * top))
    assert new is not None and rp.path is new
    every = Replanner(planner, goal, limits)
    assert len(every.spheres(moving(100.0 * top))) == 1


def test_a_replan_is_fitted_through_the_decoded_samples_spacing_apart(grasp):
    """Past the shared part (the tracked path's own poses, 5 mm apart) a re-plan's spline has
    its knots at least about `spacing` apart: the decoded samples, 0.3-2 mm apart and wobbling
    by a few mrad, are thinned in the cross-fade as elsewhere (fitted through each of them,
    the spline bent with every wobble and held the command to a few cm/s)."""
    planner, start, goal, limits = grasp
    st = ReplanSettings(inflate=0.05)
    rp = Replanner(planner, goal, limits, st)
    first = rp.first_path(start, Spheres.empty())
    ahead = pose(first, 0.7 * first.length)[:3]
    side = np.cross(first.evaluate(0.7 * first.length, 1.0)[2], [0.0, 0.0, 1.0])
    beside = obstacle(ahead + 0.03 * side / np.linalg.norm(side))
    for share in (0.1, 0.2, 0.3):
        s_now = share * first.length
        shared = rp.join_at(s_now, 0.1) - s_now
        new = rp.replan(s_now, 0.1, beside)
        assert new is not None
        knots = np.asarray(new._brk_array)
        past = np.diff(knots[knots > shared + 1e-9])
        assert len(past) > 10 and past.min() > 0.25 * st.spacing, (share, past.min())
        rp.path = first
