"""Geodesic queries: well-formed paths between given poses, both goal signs, via-points,
obstacles that lengthen the path, bad input refused with one line; the shortcut keeps only
decoder-checked segments, the monotone cubic is scipy's."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from model.checkpoint import load_checkpoint
from model.dataset import load_dataset
from model.manifold_tolerance import ManifoldTolerance
from planner.curve_length import segment_lengths
from planner.geodesic import NO_LONGER, GeodesicPlanner, PlanningError
from tests.planner.conftest import PRETRAINED
from tests.planner.metric_spheres import metric


@pytest.fixture(scope="module")
def planner(pour_graph) -> GeodesicPlanner:
    model, _, report = load_checkpoint(PRETRAINED / "pour.pt")
    warn = ManifoldTolerance.of(report, model).warn
    return GeodesicPlanner(pour_graph.vae, pour_graph, samples=200, off_manifold=warn)


@pytest.fixture(scope="module")
def demos():
    ds = load_dataset(PRETRAINED / "pour.npz")
    return [np.c_[ds.position[r], ds.orientation[r]] for r in ds.demo_slices()]


def _quat_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(2 * np.arccos(min(1.0, abs(float(a @ b))))))


def test_path_is_well_formed_and_joins_the_poses(planner, demos):
    start, goal = demos[0][0], demos[0][-1]
    geo = planner.plan(start, goal)
    n = planner.samples
    assert geo.position.shape == (n, 3) and geo.orientation.shape == (n, 4)
    assert geo.latent.shape == (n, 2) and geo.arc_length.shape == (n,)
    np.testing.assert_allclose(np.linalg.norm(geo.orientation, axis=1), 1.0, atol=1e-12)
    assert np.all(np.sum(geo.orientation[1:] * geo.orientation[:-1], axis=1) > 0)  # continuous
    assert np.all(np.diff(geo.arc_length) >= 0) and geo.length > 0 and geo.graph_length > 0
    steps = np.linalg.norm(np.diff(geo.position, axis=0), axis=1)
    assert steps.max() < 0.05  # no jumps between samples
    for pose, end in ((start, 0), (goal, -1)):
        assert np.linalg.norm(geo.position[end] - pose[:3]) < 0.02
        assert _quat_angle_deg(geo.orientation[end], pose[3:]) < 6.0
    assert geo.warnings == ()


def test_goal_sign_does_not_matter(planner, demos):
    start, goal = demos[3][0], demos[3][-1].copy()
    a = planner.plan(start, goal)
    goal[3:] *= -1
    b = planner.plan(start, goal)
    assert a.goal_sign == -b.goal_sign
    assert np.isclose(a.length, b.length) and np.allclose(a.position, b.position)


def test_via_point_is_visited(planner, demos):
    start, via, goal = demos[0][0], demos[7][len(demos[7]) // 2], demos[0][-1]
    geo = planner.plan(start, goal, via=[via])
    assert np.linalg.norm(geo.position - via[:3], axis=1).min() < 0.02
    assert geo.length > planner.plan(start, goal).length


def test_an_obstacle_lengthens_the_geodesic_and_removal_restores_it(planner, demos):
    start, goal = demos[5][0], demos[5][-1]
    free = planner.plan(start, goal)
    centre = tuple(free.position[len(free.position) // 2])
    planner.set_obstacles(*metric((centre, 0.05, 50.0)))
    try:
        bent = planner.plan(start, goal)
    finally:
        planner.set_obstacles()
    d_free = np.linalg.norm(free.position - np.asarray(centre), axis=1).min()
    d_bent = np.linalg.norm(bent.position - np.asarray(centre), axis=1).min()
    print(f"\nclosest approach to the obstacle centre: free {1e3 * d_free:.0f} mm, "
          f"with the obstacle {1e3 * d_bent:.0f} mm")  # fmt: skip
    assert d_bent > d_free + 0.02
    again = planner.plan(start, goal)
    assert np.array_equal(again.position, free.position)


def test_off_manifold_pose_gets_a_warning(planner, demos):
    far = demos[0][0].copy()
    far[:3] += [0.0, 0.0, 0.5]  # half a metre above every demonstration
    geo = planner.plan(far, demos[0][-1])
    assert len(geo.warnings) == 1 and "start: off the learned manifold" in geo.warnings[0]
    near = planner.plan(demos[0][0], demos[0][-1])  # a demonstration's own ends: no warning
    assert near.warnings == ()


@pytest.mark.parametrize(
    ("pose", "needle"),
    [
        (np.zeros(6), "needs 7 values"),
        (np.r_[0.3, 0.0, 0.3, 2.0, 0.0, 0.0, 0.0], "unit length"),
        (np.r_[np.nan, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], "finite"),
    ],
)
def test_bad_poses_are_refused(planner, demos, pose, needle):
    with pytest.raises(PlanningError, match=needle) as exc:
        planner.plan(pose, demos[0][-1])
    assert str(exc.value).startswith("start:") and "\n" not in str(exc.value)


def test_with_a_mirror_graph_the_shorter_half_plane_wins(pour_graph, pour_mirror, demos):
    vae = pour_graph.vae
    one = GeodesicPlanner(vae, pour_graph)
    other = GeodesicPlanner(vae, pour_mirror)
    both = GeodesicPlanner(vae, pour_graph, mirror=pour_mirror)
    for d in demos[:5]:
        # compared on the smoothed paths' lengths (GeodesicPlanner._finish says why)
        lengths = [p.plan(d[0], d[-1]).length for p in (one, other)]
        assert both.plan(d[0], d[-1]).length == min(lengths)
        geo = other.plan(d[0], d[-1])
        assert np.all(geo.latent[:, 0] < 0)  # the mirror graph plans in the other half-plane


def test_shortcut_keeps_only_decoded_segments_no_longer_than_the_path(planner, demos):
    """Each kept segment of the shortcut is either one step of the point path or a straight
    segment whose (run-time) decoded length is what it reports and no longer than the path
    through the points it skips."""
    start, goal = demos[2][0], demos[2][-1]
    planner.set_obstacles(*metric((0.5 * (start[:3] + goal[:3]), 0.05, 20.0)))
    try:
        codes = planner._codes([start, goal])
        legs, *_ = planner._search_legs([(start, "start"), (goal, "goal")], codes, np.inf)
        z0, path, z1 = legs[0]
        g = planner._g
        kept, seg = planner._shortcut(z0, path, z1)
        points = np.vstack([z0, g.nodes[path], z1])
        step = segment_lengths(planner._decode(points), g.spheres, g.eta)
        at = [int(np.flatnonzero(np.all(points == p, axis=1))[0]) for p in kept]
        assert at[0] == 0 and at[-1] == len(points) - 1 and np.all(np.diff(at) > 0)
        for (i, j), length in zip(itertools.pairwise(at), seg, strict=True):
            if j == i + 1:
                assert np.isclose(length, step[i], rtol=1e-9)
            else:
                decoded = planner._straight_lengths(points[[i]], points[[j]])
                assert np.isclose(length, decoded[0], rtol=1e-9)
                assert length <= NO_LONGER * step[i:j].sum() * (1 + 1e-12)
        assert len(kept) < len(points)  # the zig-zag went
    finally:
        planner.set_obstacles()
