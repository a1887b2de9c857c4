"""The planner process (real planner, forked): its answers are the paths the in-process replanner
makes, they come through the shared block (or the pipe when too large for it), and the loop's
side reads an answer in one step and switches it in the next, from the command's pose. The next
request can go out on an answer's numbers alone, before that answer is read: the two answer
blocks keep it intact while the planner writes the next."""

from __future__ import annotations

import time

import numpy as np
import pytest

import replanning.planner_process as planner_process
from controller.controller import CartesianController
from controller.quaternion import quat_angle
from geometry.spheres import Spheres
from replanning.planner_process import PlannerProcess
from replanning.replan_loop import AsyncReplans
from replanning.replanner import Replanner, ReplanSettings
from tests.replanning.test_replanner import grasp, obstacle  # noqa: F401 (a fixture)

# every request re-plans (the tracked path is not kept while clear): these tests are about the
# answers' way back, not about when to re-plan
EVERY = ReplanSettings(keep_clear=False)


def wait_answer(proc: PlannerProcess, s_now: float, timeout: float = 30.0, peek: bool = False):
    """The process's answer (`poll`), or with `peek` its numbers only (`peek`), once it comes."""
    get = proc.peek if peek else proc.poll
    t0 = time.perf_counter()
    while proc.in_flight and time.perf_counter() - t0 < timeout:
        ans = get(s_now)
        if ans is not None or not proc.in_flight:
            return ans
        time.sleep(0.001)
    raise AssertionError("no answer from the planner process")


@pytest.mark.parametrize("block_bytes", [planner_process.ANSWER_BYTES, 1000])
def test_answers_are_the_in_process_replans(grasp, monkeypatch, block_bytes):  # noqa: F811
    planner, start, goal, limits = grasp
    monkeypatch.setattr(planner_process, "ANSWER_BYTES", block_bytes)  # 1000: via the pipe
    here = Replanner(planner, goal, limits, EVERY)
    first = here.first_path(start, Spheres.empty())
    there = Replanner(planner, goal, limits, EVERY)
    there.path, there.geodesic = first, here.geodesic
    proc = PlannerProcess(there)
    try:
        # two spheres, one on the path, with velocities: the request carries them all
        mid = first.evaluate(0.5 * first.length)[0]
        obs = Spheres(np.array([[0.5, 0.0, 0.3], mid]), np.array([[0.0] * 3, [0.5, 0, 0]]),
                            np.zeros((2, 3)), np.array([0.04, 0.04]))  # fmt: skip
        for s in (0.05, 0.12):
            proc.request(s, 0.1, obs)
            ans = wait_answer(proc, s)
            assert ans is not None and ans.start_s == s and ans.join_s > s
            here.path = first if ans.based_on == 0 else here.path
            want = here.replan(s, 0.1, obs)
            for u in np.linspace(0.0, want.length, 9):
                a, b = want.evaluate(u), ans.path.evaluate(u)
                np.testing.assert_allclose(a[0], b[0], atol=1e-12)
                np.testing.assert_allclose(a[1], b[1], atol=1e-12)
            proc.accept(ans)
            assert proc.tracking == ans.path_id
        # an answer the command has already passed is late: dropped and counted
        proc.request(0.2, 0.1, obs)
        assert wait_answer(proc, 10.0) is None and proc.late == 1
    finally:
        stats = proc.close()
    assert stats is not None and stats.replans == 3


def test_async_replans_read_then_switch_from_the_command(grasp, robot_cfg, panda):  # noqa: F811
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits, EVERY)
    first = rp.first_path(start, Spheres.empty())
    ctrl = CartesianController(robot_cfg, panda, 0.03)
    ctrl.set_path(first)
    for _ in range(200):
        ctrl.timing.step()
    replans = AsyncReplans(rp, steps=1)
    obs = obstacle([0.5, 0.0, 0.3])
    try:
        replans.step(1, ctrl, obs)  # asks
        assert replans.proc.in_flight
        t0 = time.perf_counter()
        i = 2
        while replans._pending is None and time.perf_counter() - t0 < 30.0:
            replans.step(i, ctrl, obs)  # polls; the command stands still meanwhile
            i += 1
            time.sleep(0.001)
        assert replans._pending is not None
        assert ctrl.timing.path is first  # read, not yet switched
        before = ctrl.timing.last_command
        replans.step(i, ctrl, obs)
        assert ctrl.timing.path is not first and replans._pending is None
        cmd = ctrl.timing.step()  # the next command continues from the last one
        assert np.linalg.norm(cmd.position - before.position) < 1e-3
        assert quat_angle(cmd.quat, before.quat) < 1e-2
    finally:
        summary = replans.finish()
    assert summary["answers"] >= 1 and summary["late_plans"] == 0


def test_the_next_request_goes_out_before_the_answer_is_read(grasp):  # noqa: F811
    """Peek at answer 1, ask for plan 2 based on it at once, let the planner answer that, and
    only then read answer 1: it is answer 1 (its own block), and answer 2 is based on it. With
    both still unread, a third request is refused: its answer would go into answer 1's block."""
    planner, start, goal, limits = grasp
    rp = Replanner(planner, goal, limits, EVERY)
    rp.first_path(start, Spheres.empty())
    proc = PlannerProcess(rp)
    try:
        obs = obstacle([0.5, 0.0, 0.3])
        proc.request(0.05, 0.1, obs)
        note1 = wait_answer(proc, 0.05, peek=True)
        assert note1 is not None and note1.path_id >= 1 and note1.start_s == 0.05
        proc.request(0.02, 0.1, obs, based_on=note1.path_id)  # 2 cm along plan 1
        t0 = time.perf_counter()
        while not proc.answer_waiting and time.perf_counter() - t0 < 30.0:
            time.sleep(0.001)
        assert proc.answer_waiting  # answer 2 is written, answer 1 not yet read
        proc.tracking = note1.path_id  # as if plan 1 were switched in
        note2 = proc.peek(0.02)
        assert note2 is not None and note2.based_on == note1.path_id
        with pytest.raises(RuntimeError, match="fetch the older answer"):
            proc.request(0.03, 0.1, obs, based_on=note2.path_id)
        ans1 = proc.fetch(note1)
        assert ans1 is not None and ans1.path_id == note1.path_id
        assert (ans1.start_s, ans1.join_s) == (note1.start_s, note1.join_s)
        assert ans1.path.length > 0.02
        ans2 = proc.fetch(note2)
        assert ans2 is not None and ans2.path_id == note2.path_id != ans1.path_id
        assert ans2.based_on == ans1.path_id and ans2.start_s == 0.02
    finally:
        stats = proc.close()
    assert stats is not None and stats.replans == 3  # the first path and the two re-plans
