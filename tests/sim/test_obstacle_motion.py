"""Scripted obstacle motions: velocity and acceleration are the derivatives of the position."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import TypeAdapter

from sim.obstacle_motion import Motion, ObstacleSpec, ScriptedObstacles, motion_at

MOTIONS = [
    {"type": "static", "position": [0.4, 0.1, 0.3]},
    {"type": "linear", "start": [0.5, 0.4, 0.2], "end": [0.5, -0.4, 0.3],
     "t_start": 0.5, "t_end": 2.5},
    {"type": "circle", "center": [0.4, 0.0, 0.4], "radius": 0.15, "period": 3.0, "axis": [0, 1, 1]},
    {"type": "oscillate", "center": [0.3, 0.0, 0.5], "amplitude": [0.1, 0.0, 0.05], "period": 2.0},
    {"type": "wander", "center": [0.5, 0.0, 0.3], "extent": [0.2, 0.1, 0.05], "seed": 3},
]  # fmt: skip


@pytest.mark.parametrize("spec", MOTIONS, ids=[m["type"] for m in MOTIONS])
def test_derivatives_match_finite_differences(spec):
    motion = TypeAdapter(Motion).validate_python(spec)
    h = 1e-5
    for t in np.linspace(0.0, 3.0, 31):
        _, v, a = motion_at(motion, t)
        pp, vp, _ = motion_at(motion, t + h)
        pm, vm, _ = motion_at(motion, t - h)
        np.testing.assert_allclose((pp - pm) / (2 * h), v, atol=1e-5)
        np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-3)


def test_linear_goes_from_start_to_end_and_rests():
    motion = TypeAdapter(Motion).validate_python(MOTIONS[1])
    np.testing.assert_allclose(motion_at(motion, 0.0)[0], MOTIONS[1]["start"])
    np.testing.assert_allclose(motion_at(motion, 9.0)[0], MOTIONS[1]["end"])
    assert np.all(motion_at(motion, 9.0)[1] == 0)


def test_circle_keeps_its_radius():
    motion = TypeAdapter(Motion).validate_python(MOTIONS[2])
    for t in np.linspace(0, 3, 10):
        centre = np.array(MOTIONS[2]["center"])
        assert np.linalg.norm(motion_at(motion, t)[0] - centre) == pytest.approx(0.15)


def test_seeded_shift_and_offset():
    specs = [ObstacleSpec.model_validate({"radius": 0.05, "motion": m}) for m in MOTIONS]
    k = len(specs)
    obs = ScriptedObstacles(specs, np.full(k, 0.5), np.full((k, 3), 0.01))
    state = obs.state(1.0)
    np.testing.assert_allclose(state.position[0], np.array(MOTIONS[0]["position"]) + 0.01)
    assert state.radius.tolist() == [0.05] * k


def test_track_is_every_state_at_once():
    specs = [ObstacleSpec.model_validate({"radius": 0.05, "motion": m}) for m in MOTIONS]
    k = len(specs)
    shift, offset = np.linspace(0.1, 0.4, k), np.arange(3.0 * k).reshape(k, 3) * 1e-3
    obs = ScriptedObstacles(specs, shift, offset)
    times = np.linspace(0.0, 9.0, 37)
    track = obs.track(times)
    for i, t in enumerate(times):
        state = track.state(i)
        for k, spec in enumerate(specs):
            p, v, a = motion_at(spec.motion, t - shift[k])
            np.testing.assert_allclose(state.position[k], p + offset[k], atol=1e-15)
            np.testing.assert_allclose(state.velocity[k], v, atol=1e-15)
            np.testing.assert_allclose(state.acceleration[k], a, atol=1e-15)


def test_wander_stays_in_its_box_and_differs_by_seed():
    spec = {"type": "wander", "center": [0.5, 0.0, 0.3], "extent": [0.2, 0.1, 0.05]}
    t = np.linspace(0.0, 600.0, 200_001)
    a = TypeAdapter(Motion).validate_python({**spec, "seed": 1})
    b = TypeAdapter(Motion).validate_python({**spec, "seed": 2})
    p, v, _ = a.along(t)
    dev = np.abs(p - np.array(spec["center"]))
    assert np.all(dev <= np.array(spec["extent"]) + 1e-12)
    assert np.all(dev.max(axis=0) > 0.6 * np.array(spec["extent"]))  # it does roam the box
    assert np.abs(p - b.along(t)[0]).max() > 0.05
    assert np.linalg.norm(v, axis=1).max() < 0.5
