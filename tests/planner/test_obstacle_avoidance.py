"""Obstacles on the grasp demonstrations' paths: spheres of radius 5 cm that the
obstacle-free geodesic passes through; with them the planner's path keeps at least r + 1 cm from
every centre (soft metric plus the hard mode with a 1 cm clearance); removing them restores the
obstacle-free weights bit for bit."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from model.dataset import load_dataset
from planner.geodesic import GeodesicPlanner, PlanningError
from tests.planner.conftest import PRETRAINED
from tests.planner.metric_spheres import metric

RADIUS, ETA, CLEARANCE = 0.05, 20.0, 0.01
REQUIRED = RADIUS + 0.01  # the acceptance bound: r + 1 cm from each centre


def polyline_distance(path: np.ndarray, centre: np.ndarray) -> float:
    """Smallest distance from `centre` to the polyline through `path` (N, 3)."""
    a, ab = path[:-1], np.diff(path, axis=0)
    t = np.clip(((centre - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-18), 0.0, 1.0)
    return float(np.linalg.norm(a + t[:, None] * ab - centre, axis=1).min())


@pytest.fixture(scope="module")
def setup(grasp_graph, grasp_mirror):
    ds = load_dataset(PRETRAINED / "grasp.npz")
    planner = GeodesicPlanner(grasp_graph.vae, grasp_graph, samples=200, mirror=grasp_mirror)
    cases = []
    for rows in ds.demo_slices():
        x, q = ds.position[rows], ds.orientation[rows]
        start, goal = np.r_[x[0], q[0]], np.r_[x[-1], q[-1]]
        planner.set_obstacles()
        free = planner.plan(start, goal)
        cases.append((x, start, goal, free))
    return planner, cases


def spheres_on_demo(x: np.ndarray, free, n: int) -> list[tuple]:
    """n spheres on the demo's path: the demo points nearest to the obstacle-free geodesic at
    evenly spaced fractions of its arc length, as (centre, radius, eta)."""
    arc = free.arc_length / free.arc_length[-1]
    fractions = [0.5] if n == 1 else np.linspace(0, 1, n + 2)[1:-1]
    centres = [x[np.argmin(np.linalg.norm(x - free.position[np.searchsorted(arc, f)], axis=1))]
               for f in fractions]  # fmt: skip
    return [(c, RADIUS, ETA) for c in centres]


def walled_off(planner: GeodesicPlanner, spheres: list[tuple], start, goal) -> bool:
    """Whether the spheres cut the learned manifold's decoded surface through: even with the
    graph cut exactly at r (only the nodes that decode inside a sphere removed), no path is
    left, so no geodesic can keep r + 1 cm, nor even stay outside the spheres, and the planner
    is right to refuse."""
    planner.set_obstacles(*metric(*spheres), hard=True, clearance=0.0)
    try:
        planner.plan(start, goal)
    except PlanningError:
        return True
    return False


@pytest.mark.parametrize("n", [1, 2, 4])
def test_spheres_on_the_path_are_kept_clear(setup, n):
    planner, cases = setup
    bases = [g.weights.copy() for g in planner.graphs]
    clear, unreachable = [], 0
    for x, start, goal, free in cases:
        spheres = spheres_on_demo(x, free, n)
        through = min(polyline_distance(free.position, c) for c, _, _ in spheres)
        assert through < RADIUS  # the obstacle-free geodesic passes through an obstacle
        planner.set_obstacles(*metric(*spheres), hard=True, clearance=CLEARANCE)
        try:
            geo = planner.plan(start, goal)
        except PlanningError as exc:  # the spheres wall off the learned manifold: no path
            assert "not reachable" in str(exc)
            assert walled_off(planner, spheres, start, goal)
            unreachable += 1
            continue
        assert not geo.warnings
        clear.append(min(polyline_distance(geo.position, c) for c, _, _ in spheres))
        assert geo.length > free.length
    planner.set_obstacles()
    for g, base in zip(planner.graphs, bases, strict=True):  # removal restores them bit for bit
        assert np.array_equal(g.weights, base)
    print(f"\n{n} sphere(s) r {RADIUS} m on each of {len(cases)} grasp demos: "
          f"{len(clear)} planned, {unreachable} unreachable; clearance from the centres "
          f"min {1e3 * min(clear):.1f} mm (need {1e3 * REQUIRED:.0f})")  # fmt: skip
    assert min(clear) >= REQUIRED
    if n < 4:
        assert unreachable == 0
    else:  # four spheres 10 cm apart along a 0.5 m path can wall off the learned manifold
        assert len(clear) >= len(cases) - 1


# the soft metric alone (paper eq. 14): the cost scales a geodesic's distance to a sphere on the
# demonstrated path is measured at, and the one from which it keeps r + 1 cm (docs/usage.md)
SOFT_ETAS = (0.0, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
SOFT_CLEAR_ETA = 1e7
# m: a larger eta may find a path this much nearer (4 mm, measured, deep inside the sphere while
# a small eta moves the path about in it)
MONOTONE_SLACK = 0.005


def soft_clearances(planner: GeodesicPlanner, x, start, goal, free) -> list[float]:
    """The geodesic's smallest distance to a sphere on the demo's path, for each of SOFT_ETAS,
    with the soft metric alone."""
    (sphere,) = spheres_on_demo(x, free, 1)
    out = []
    for eta in SOFT_ETAS:
        planner.set_obstacles(*metric((sphere[0], sphere[1], eta)))
        out.append(polyline_distance(planner.plan(start, goal).position, sphere[0]))
    planner.set_obstacles()
    return out


def test_the_soft_metric_alone_bends_the_geodesic_out_of_the_sphere(setup):
    """Without the hard cut: the larger eta, the farther the geodesic keeps from a sphere on the
    demonstrated path, and from SOFT_CLEAR_ETA on it keeps r + 1 cm from it on every grasp
    demo. (With the paper's Gaussian as wide as the radius it did not: the ways round a sphere
    on a grasp demo stay within a few centimetres of it, and as eta grows the ratio of their
    cost to the way through tends to a constant, so at eta 1e7 4 of 8 were still within r + 1 cm
    of the centre: model.obstacle_width.)"""
    planner, cases = setup
    for k, (x, start, goal, free) in enumerate(cases):
        d = soft_clearances(planner, x, start, goal, free)
        assert d[0] < RADIUS, f"demo {k}: the obstacle-free geodesic passes through the sphere"
        assert all(b >= a - MONOTONE_SLACK for a, b in pairwise(d)), (k, np.round(d, 3))
        assert d[SOFT_ETAS.index(SOFT_CLEAR_ETA)] >= REQUIRED, (k, np.round(d, 3))


def test_the_soft_metric_alone_bends_the_pour_geodesics_too(pour_graph, pour_mirror):
    ds = load_dataset(PRETRAINED / "pour.npz")
    planner = GeodesicPlanner(pour_graph.vae, pour_graph, samples=200, mirror=pour_mirror)
    for k, rows in enumerate(ds.demo_slices()[::3]):
        x, q = ds.position[rows], ds.orientation[rows]
        start, goal = np.r_[x[0], q[0]], np.r_[x[-1], q[-1]]
        planner.set_obstacles()
        d = soft_clearances(planner, x, start, goal, planner.plan(start, goal))
        assert all(b >= a - MONOTONE_SLACK for a, b in pairwise(d)), (k, np.round(d, 3))
        assert d[SOFT_ETAS.index(SOFT_CLEAR_ETA)] >= REQUIRED, (k, np.round(d, 3))
