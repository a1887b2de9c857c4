"""The table barrier (controller.constraints.TableClearance): its distances and its rows' rate."""

from __future__ import annotations

import numpy as np

from controller.constraints import StepContext, TableClearance
from controller.dynamics import RobotDynamics
from controller.link_distances import LinkDistances
from geometry.spheres import Spheres

# an arm stretched forward and down to its joint-2 limit, the wrist a few cm above the table
# (where bench/soak.py's squeeze happened)
LOW = np.array([0.9936, 1.68, -1.3022, -1.774, 1.4024, 0.1422, -2.7327])


def _placed(panda, robot_cfg, q, dq):
    dyn = RobotDynamics(panda)
    dyn.update(q, dq)
    distances = LinkDistances(panda, robot_cfg.capsules)
    distances.place(dyn)
    table = TableClearance(robot_cfg.qp, distances, 0.0)
    return dyn, distances, table


def test_distances_are_each_capsules_lowest_point_above_the_plane(panda, robot_cfg):
    _, distances, table = _placed(panda, robot_cfg, LOW, np.zeros(7))
    smallest = table.update()
    labels = [distances.labels[c] for c in table.capsules]
    assert "panda_link0" not in labels and "panda_link1" not in labels  # they cannot descend
    assert len(labels) == len(robot_cfg.capsules) - 2
    a, b = distances.a_world[table.capsules], distances.b_world[table.capsules]
    expect = np.minimum(a[:, 2], b[:, 2]) - distances.radius[table.capsules]
    np.testing.assert_allclose(table.distance, expect, atol=1e-15)
    assert smallest == table.distance.min()
    assert labels[int(np.argmin(table.distance))] == "panda_link6"
    assert 0.0 < smallest < 0.03  # the wrist is close to the table here


def test_row_rate_is_the_finite_difference_of_the_distance(panda, robot_cfg):
    """G dq of each row is d' (the plane still): checked against distances a microstep apart."""
    rng = np.random.default_rng(3)
    dq = rng.uniform(-0.5, 0.5, 7)
    dyn, _, table = _placed(panda, robot_cfg, LOW, dq)
    table.update()
    ctx = StepContext(dyn, dyn.nle.copy(), Spheres.empty(), None, 0.03)
    G, lower, upper = table.rows(ctx)
    near = table.distance < robot_cfg.qp.influence_distance
    assert len(lower) == int(np.count_nonzero(near)) >= 3 and np.all(upper > 1e19)
    h = 1e-6
    d = []
    for sign in (1.0, -1.0):
        _, _, t = _placed(panda, robot_cfg, LOW + sign * h * dq, dq)
        t.update()
        d.append(t.distance[near])
    rate = (d[0] - d[1]) / (2 * h)
    np.testing.assert_allclose(G @ dq, rate, atol=1e-6)
