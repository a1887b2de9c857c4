"""Link distances against python-fcl and the exact capsule-sphere formula; the influence filter."""

from __future__ import annotations

import fcl
import numpy as np

from controller.dynamics import RobotDynamics
from controller.link_distances import LinkDistances, segment_point_distance
from geometry.spheres import Spheres


def _obstacles(centres, radius):
    k = len(centres)
    return Spheres(
        np.asarray(centres, float), np.zeros((k, 3)), np.zeros((k, 3)), np.full(k, radius)
    )


def _fcl_pair(dist, c, centre, radius):
    """python-fcl's own distance and nearest link point for capsule c and a sphere."""
    a, b = dist.a_world[c], dist.b_world[c]
    axis = b - a
    cap = fcl.CollisionObject(fcl.Capsule(float(dist.radius[c]), float(np.linalg.norm(axis))),
                              fcl.Transform(dist.capsule_rotation[c], 0.5 * (a + b)))  # fmt: skip
    sphere = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform(np.asarray(centre, float)))
    result = fcl.DistanceResult()
    d = fcl.distance(cap, sphere, fcl.DistanceRequest(enable_nearest_points=True), result)
    return d, np.array(result.nearest_points[0])


def test_closed_form_pairs_match_python_fcl(panda, robot_cfg):
    """Shapes apart are measured in closed form (compiled), python-fcl's own formula: the
    distance and the nearest link point agree with FCL to rounding, the normal runs from the
    sphere to the link point and the link point lies on the capsule."""
    rng = np.random.default_rng(1)
    dyn = RobotDynamics(panda)
    dist = LinkDistances(panda, robot_cfg.capsules)
    lo, hi = np.array(robot_cfg.position_min), np.array(robot_cfg.position_max)
    checked = 0
    for _ in range(30):
        dyn.update(rng.uniform(lo, hi), np.zeros(7))
        dist.place(dyn)
        i = int(rng.integers(len(robot_cfg.capsules)))
        centre = 0.5 * (dist.a_world[i] + dist.b_world[i]) + rng.normal(scale=0.15, size=3)
        obs = _obstacles([centre], 0.05)
        pairs = dist.compute(obs, influence=10.0, max_pairs=64, per_obstacle=64)
        for j in range(len(pairs.distance)):
            c = int(pairs.capsule[j])
            d_fcl, p_fcl = _fcl_pair(dist, c, centre, 0.05)
            if d_fcl <= 1e-3:
                continue
            assert abs(pairs.distance[j] - d_fcl) < 1e-9
            np.testing.assert_allclose(pairs.link_point[j], p_fcl, atol=1e-9)
            np.testing.assert_allclose(
                pairs.link_point[j] - pairs.normal[j] * pairs.distance[j],
                centre + 0.05 * pairs.normal[j],
                atol=1e-12,
            )
            exact = segment_point_distance(dist.a_world[c], dist.b_world[c], pairs.link_point[j])
            assert abs(exact - dist.radius[c]) < 1e-12
            checked += 1
        assert pairs.min_distance == min(pairs.distance)
    assert checked > 100


def test_an_overlapping_pair_gets_a_negative_signed_distance(panda, robot_cfg):
    """A sphere sunk 1-2 cm into a link: FCL's signed distance (penetration depth), near the
    exact overlap, and a unit normal from the sphere's centre towards the link's axis."""
    rng = np.random.default_rng(2)
    dyn = RobotDynamics(panda)
    dist = LinkDistances(panda, robot_cfg.capsules)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    dist.place(dyn)
    for i in range(len(robot_cfg.capsules)):
        mid = 0.5 * (dist.a_world[i] + dist.b_world[i])
        axis = dist.b_world[i] - dist.a_world[i]
        side = np.cross(axis if np.linalg.norm(axis) > 1e-9 else [0, 0, 1.0], rng.normal(size=3))
        side /= np.linalg.norm(side)
        depth = rng.uniform(0.01, 0.02)
        centre = mid + (dist.radius[i] + 0.05 - depth) * side
        pairs = dist.compute(_obstacles([centre], 0.05), influence=0.15, max_pairs=64)
        exact = segment_point_distance(dist.a_world, dist.b_world, centre) - dist.radius - 0.05
        assert pairs.min_distance < 0.0
        assert abs(pairs.min_distance - exact.min()) < 1e-3
        np.testing.assert_allclose(np.linalg.norm(pairs.normal, axis=1), 1.0, atol=1e-12)


def test_only_pairs_inside_the_influence_distance(panda, robot_cfg):
    dyn = RobotDynamics(panda)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    dist = LinkDistances(panda, robot_cfg.capsules)
    dist.place(dyn)
    far = _obstacles([[2.0, 2.0, 2.0]], 0.05)
    pairs = dist.compute(far, influence=0.15, max_pairs=24)
    assert len(pairs.distance) == 0
    assert 2.0 < pairs.min_distance < 4.0  # the nearest pair is still measured, by FCL
    tcp = dyn.tcp_position
    near = _obstacles([tcp + [0.0, 0.0, -0.12]], 0.05)
    pairs = dist.compute(near, influence=0.15, max_pairs=24)
    assert len(pairs.distance) >= 1
    assert np.all(pairs.distance < 0.15)
    assert np.all(np.diff(pairs.distance) >= -1e-9)  # closest first
    labels = {dist.labels[c] for c in pairs.capsule}
    assert "fingers" in labels


def test_every_capsule_near_a_sphere_gets_a_pair_by_default(panda, robot_cfg):
    """With the shipped configuration every capsule within the influence distance of a sphere
    is a QP pair: a capsule left out would move there with no barrier (a sphere at the wrist,
    near three capsules at once or more)."""
    dyn = RobotDynamics(panda)
    dist = LinkDistances(panda, robot_cfg.capsules)
    dyn.update(np.array(robot_cfg.impedance.posture), np.zeros(7))
    dist.place(dyn)
    k = [c.link for c in robot_cfg.capsules].index("panda_link6")
    centre = dist.b_world[k] + np.array([0.0, 0.0, 0.12])
    qp = robot_cfg.qp
    near = [
        c for c in range(len(robot_cfg.capsules))
        if segment_point_distance(dist.a_world[c], dist.b_world[c], centre) - dist.radius[c] - 0.04
        < qp.influence_distance
    ]  # fmt: skip
    pairs = dist.compute(_obstacles([centre], 0.04), qp.influence_distance, qp.max_distance_rows,
                         qp.max_pairs_per_obstacle)  # fmt: skip
    assert len(near) >= 3
    assert sorted(pairs.capsule.tolist()) == near
