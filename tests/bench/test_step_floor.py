"""The control step's floor (bench/step_floor.py) replays the steps' own library calls."""

import numpy as np

from bench.control_step import run
from bench.step_floor import FLOOR_PARTS, FloorRecorder, replay


def test_the_floor_replays_the_steps_own_qp_and_pairs():
    """Replayed back to back, the strict QPs give the answers the controller's steps got, the
    FCL pairs are the steps' own (only overlapping pairs: none with the bench's spheres 6-8 cm
    away), and each library's time is counted."""
    recorder = FloorRecorder()
    _, ctrl, panda = run(200, with_obstacles=True, recorder=recorder)
    floor = replay(recorder.steps, ctrl, panda)
    assert len(recorder.steps) == 200
    assert all(len(st.capsule) == 0 for st in recorder.steps)
    got = floor["answer"]
    want = np.array([st.answer for st in recorder.steps])
    scale = np.abs(want).max(axis=1, keepdims=True) + 1.0
    assert np.all(np.abs(got - want) / scale < 1e-3), np.abs(got - want).max()
    for p in FLOOR_PARTS:
        assert np.all(floor[p] > 0.0 if p != "fcl" else floor[p] >= 0.0), p
    assert np.allclose(floor["total"], sum(floor[p] for p in FLOOR_PARTS), rtol=0.05)
