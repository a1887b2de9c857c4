"""The replan loops' bookkeeping: the planner's rate while obstacles move, the latent curves
kept for the run's figure (a bounded number, the last one always), and the real-time loop's
leaving a read or switch to a later cycle when too little of the millisecond is left."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from replanning.replan_loop import (
    MAX_DEFERRED,
    READ_US,
    AsyncReplans,
    CurveLog,
    rate_while_moving,
)


def test_curve_log_keeps_one_per_interval_and_the_last():
    log = CurveLog(SimpleNamespace(geodesic=SimpleNamespace(latent=np.zeros((3, 2)))), every=100)
    for step in range(1, 1001, 10):  # a switch every 10 steps: 100 of them
        log.add(step, np.full((3, 2), step, dtype=float))
    items = log.items()
    steps = [s for s, _ in items]
    assert steps[0] == 0 and steps[-1] == 991  # the first plan and the last switch
    assert np.all(np.diff(steps[:-1]) >= 100) and len(items) <= 12
    assert all(np.all(c == s) for s, c in items[1:])


def test_curve_log_stays_bounded_in_a_long_run():
    """An hour at a switch every 5 ms: at most `limit` curves, the first plan among them, evenly
    spread (one per doubled interval), and the last switch."""
    log = CurveLog(SimpleNamespace(geodesic=SimpleNamespace(latent=np.zeros((3, 2)))), every=100,
                   limit=50)  # fmt: skip
    last = 3_600_000 - 5
    for step in range(5, last + 1, 5):
        log.add(step, np.full((3, 2), step, dtype=float))
    steps = [s for s, _ in log.items()]
    assert len(steps) <= 51 and steps[0] == 0 and steps[-1] == last
    gaps = np.diff(steps[:-1])
    assert np.all(gaps == gaps[0]) and gaps[0] >= 3_600_000 / 50 / 2  # evenly over the hour
    assert all(np.all(c == s) for s, c in log.items()[1:])


def test_rate_counts_answers_over_the_moving_steps():
    n, dt = 1000, 0.001
    pos = np.zeros((n, 1, 3))
    pos[200:600, 0, 0] = np.linspace(0.0, 0.4, 400)  # moves at steps 201-599: 399 steps
    pos[600:, 0, 0] = 0.4
    answers = list(range(205, 600, 10)) + [700, 800]  # 40 while moving, 2 after
    assert rate_while_moving(answers, pos, dt) == pytest.approx(40 / (399 * dt))
    assert rate_while_moving(answers, np.zeros((n, 1, 3)), dt) == 0.0


def test_a_short_cycle_defers_a_read_but_not_for_long():
    loop = AsyncReplans.__new__(AsyncReplans)  # the bookkeeping only: no planner process
    loop.deferred, loop._deferred_run = 0, 0
    assert not loop._defer(READ_US + 1.0, READ_US)  # time enough: done now
    # too little time left: left to the next cycles, at most MAX_DEFERRED in a row
    assert [loop._defer(0.0, READ_US) for _ in range(MAX_DEFERRED + 1)] == [True] * MAX_DEFERRED + [
        False
    ]
    assert loop.deferred == MAX_DEFERRED
    assert loop._defer(0.0, READ_US)  # the count starts again after one was done
