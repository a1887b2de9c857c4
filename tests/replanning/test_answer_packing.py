"""replanning.answer_packing: a planner answer packed into floats comes back the same answer."""

from __future__ import annotations

import numpy as np
import pytest

from controller.pose_path import PosePath
from replanning.answer_packing import PlanAnswer, pack_answer, unpack_answer
from tests.controller.test_pose_path import LIM, example_path


@pytest.mark.parametrize("kind", ["waypoints", "samples"])  # several pieces, or one
def test_packed_answer_is_the_same_answer(kind: str) -> None:
    path = example_path(kind)
    latent = np.random.default_rng(0).normal(size=(200, 2))
    goal = np.arange(7.0)
    ans = PlanAnswer(7, 3, 0.125, 0.25, path, 4.5, latent, goal)
    back = unpack_answer(pack_answer(ans).copy(), LIM)
    numbers = (back.path_id, back.based_on, back.start_s, back.join_s, back.ms)
    assert numbers == (7, 3, 0.125, 0.25, 4.5)
    assert np.array_equal(back.latent, latent) and np.array_equal(back.goal, goal)
    # kept apart from the path's buffer: a record of latent curves must not keep paths alive
    assert back.latent.base is None and back.goal.base is None
    got = back.path
    assert got.stops == path.stops and got.n_pieces == path.n_pieces
    assert got.limits is LIM and got.rho == path.rho
    assert got.tangential_acceleration == path.tangential_acceleration
    assert got.lookahead == path.lookahead
    for s in np.linspace(-0.01, path.length + 0.01, 57):
        for a, b in zip(path.evaluate(s, 0.3, 0.2), got.evaluate(s, 0.3, 0.2), strict=True):
            assert np.array_equal(a, b)
        assert got.speed_cap(s) == path.speed_cap(s)
        p, q, *_ = path.evaluate(s)
        assert got.project(p + 1e-3, q) == path.project(p + 1e-3, q)
        assert got.project(p, q, near=s + 1e-4) == path.project(p, q, near=s + 1e-4)
    assert np.array_equal(got.cap_grid[1], path.cap_grid[1])
    with pytest.raises(ValueError):  # the path's arrays are views of the packed ones, read-only
        got.cap_grid[1][0] = 0.0


def test_answer_without_path_latent_or_goal() -> None:
    back = unpack_answer(pack_answer(PlanAnswer(-1, 2, 0.5, np.inf, None, 1.0)), LIM)
    assert back.path is None and back.latent is None and back.goal is None
    assert back.based_on == 2 and back.join_s == np.inf


def test_truncated_answer_is_refused() -> None:
    flat = pack_answer(PlanAnswer(1, 0, 0.0, 0.1, example_path("samples"), 1.0))
    with pytest.raises(ValueError, match="does not match its header"):
        unpack_answer(flat[:-1], LIM)
    with pytest.raises(ValueError, match="does not match its header"):
        PosePath.from_array(flat[8:-1], LIM)
