"""PathTiming with the real Ruckig: arrival, Cartesian limits, stop points, path replacement."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from ruckig import Result

from controller.path_timing import CartesianCommand, PathTiming
from controller.pose_path import PosePath
from controller.quaternion import quat_angle, quat_error_rotvec, quat_from_rotvec, quat_multiply
from controller.robot_config import TimingLimits

LIM = TimingLimits()
DT = 0.001
Q_DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def rotated(rotvec: list[float], q: np.ndarray = Q_DOWN) -> np.ndarray:
    return quat_multiply(quat_from_rotvec(rotvec), q)


def zigzag_path() -> PosePath:
    ps = [[0.40, 0.00, 0.30], [0.60, 0.20, 0.35], [0.45, 0.42, 0.25], [0.70, 0.50, 0.42]]
    qs = [Q_DOWN, rotated([0, 0, 0.6]), rotated([0.5, 0, 0.6]), rotated([0.5, 0.7, 0.0])]
    return PosePath.from_waypoints(np.hstack([ps, qs]), LIM)


def arc_path(radius: float = 0.15, n: int = 200) -> PosePath:
    th = np.linspace(0.0, math.pi, n)
    pos = np.stack([0.5 + radius * np.cos(th), radius * np.sin(th), 0.3 + 0.05 * th / math.pi], 1)
    quats = np.array([rotated([0.0, 0.3 * t, 0.8 * t]) for t in th])
    return PosePath.from_samples(pos, quats, LIM)


def tight_turn_path() -> PosePath:
    """Straight, then a 4 cm radius quarter circle, then straight: the curvature cap binds."""
    x = np.linspace(0.0, 0.3, 150)
    th = np.linspace(0.0, math.pi / 2, 80)[1:]
    y = np.linspace(0.04, 0.3, 120)[1:]
    pos = np.concatenate(
        [
            np.stack([0.3 + x, 0 * x, 0.3 + 0 * x], 1),
            np.stack([0.6 + 0.04 * np.sin(th), 0.04 - 0.04 * np.cos(th), 0.3 + 0 * th], 1),
            np.stack([0.64 + 0 * y, y, 0.3 + 0 * y], 1),
        ]
    )
    return PosePath.from_samples(pos, np.tile(Q_DOWN, (len(pos), 1)), LIM)


def run(timing: PathTiming, max_steps: int = 60_000) -> list[CartesianCommand]:
    cmds = []
    for _ in range(max_steps):
        cmds.append(timing.step())
        if cmds[-1].done:
            return cmds
    raise AssertionError("the timing did not finish")


def assert_within_limits(cmds: list[CartesianCommand], lim: TimingLimits = LIM) -> None:
    """Finite differences and the returned derivatives stay within the limits (+2%, + tiny)."""
    P = np.array([c.position for c in cmds])
    Q = np.array([c.quat for c in cmds])
    v_fd = np.diff(P, axis=0) / DT
    w_fd = quat_error_rotvec(Q[1:], Q[:-1]) / DT
    a_fd = np.diff(v_fd, axis=0) / DT
    al_fd = np.diff(w_fd, axis=0) / DT

    def peak(x: np.ndarray) -> float:
        return float(np.linalg.norm(x, axis=1).max())

    def ok(value: float, limit: float, tiny: float) -> bool:
        return value <= 1.02 * limit + tiny

    for name, fd, ret, limit, tiny in [
        ("linear velocity", v_fd, [c.lin_vel for c in cmds], lim.max_linear_velocity, 1e-6),
        ("angular velocity", w_fd, [c.ang_vel for c in cmds], lim.max_angular_velocity, 1e-6),
        ("linear accel", a_fd, [c.lin_acc for c in cmds], lim.max_linear_acceleration, 1e-3),
        ("angular accel", al_fd, [c.ang_acc for c in cmds], lim.max_angular_acceleration, 1e-3),
    ]:
        assert ok(peak(fd), limit, tiny), f"{name}: finite difference {peak(fd):.4f} > {limit}"
        assert ok(peak(np.array(ret)), limit, tiny), f"{name}: returned {peak(np.array(ret)):.4f}"
    # the returned velocities are the derivatives of the commanded poses
    V = np.array([c.lin_vel for c in cmds])
    W = np.array([c.ang_vel for c in cmds])
    assert peak(v_fd - 0.5 * (V[1:] + V[:-1])) < 1e-4
    assert peak(w_fd - 0.5 * (W[1:] + W[:-1])) < 1e-3


def assert_arrives(cmds: list[CartesianCommand], path: PosePath) -> None:
    end = cmds[-1]
    assert end.done and end.s == path.length and end.s_dot == 0.0
    assert np.linalg.norm(end.position - path.end_pose[:3]) < 1e-12
    assert quat_angle(end.quat, path.end_pose[3:]) < 1e-9
    assert np.linalg.norm(end.lin_vel) == 0.0 and np.linalg.norm(end.ang_vel) == 0.0


# ----------------------------------------------------------------------------- whole paths
def test_zigzag_arrives_within_limits_and_stops_at_corners() -> None:
    path = zigzag_path()
    timing = PathTiming(LIM)
    timing.set_path(path)
    cmds = run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds)
    assert timing.errors == 0
    s = np.array([c.s for c in cmds])
    assert np.all(np.diff(s) >= -1e-12)  # never runs backwards (no overshoot at corners)
    assert cmds[0].s < 1e-6 and np.linalg.norm(cmds[0].position - path.start_pose[:3]) < 1e-6
    for stop in path.stops:
        at = [c for c in cmds if c.s == stop]
        assert at, f"the timing never rested at the stop s={stop}"
        assert all(c.s_dot == 0.0 and np.linalg.norm(c.lin_vel) == 0.0 for c in at)
        assert all(np.linalg.norm(c.ang_vel) == 0.0 for c in at)
    # it reaches the speed limit on the long segments (the test would catch a crawling timing)
    assert max(c.s_dot for c in cmds) > 0.95 * LIM.max_linear_velocity
    # more steps return the same final command
    assert timing.step() is cmds[-1] and timing.done


def test_arc_arrives_within_limits() -> None:
    path = arc_path()
    timing = PathTiming(LIM)
    timing.set_path(path)
    cmds = run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds)
    assert len(path.stops) == 1
    assert min(c.s_dot for c in cmds[1:-1]) > 0.0  # one smooth motion, no stop on the way


def test_tight_turn_slows_down_in_time() -> None:
    path = tight_turn_path()
    timing = PathTiming(LIM)
    timing.set_path(path)
    cmds = run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds)
    speed = np.array([np.linalg.norm(c.lin_vel) for c in cmds])
    assert speed.max() > 0.24  # full speed on the straights
    mid = path.project(
        [0.6 + 0.04 * math.sin(math.pi / 4), 0.04 - 0.04 * math.cos(math.pi / 4), 0.3], Q_DOWN
    )
    i = int(np.argmin([abs(c.s - mid) for c in cmds]))
    assert speed[i] < math.sqrt(0.5 * LIM.max_linear_acceleration * 0.04) * 1.05


def test_tight_circle_from_rest_keeps_the_combined_acceleration() -> None:
    """Speeding up on a curve: tangential and normal accelerations add up to the budget."""
    th = np.linspace(0.0, 2 * math.pi, 400)
    pos = np.stack([0.5 + 0.05 * np.cos(th), 0.05 * np.sin(th), 0.3 + 0.02 * th], 1)
    path = PosePath.from_samples(pos, np.tile(Q_DOWN, (len(th), 1)), LIM)
    timing = PathTiming(LIM)
    timing.set_path(path)
    cmds = run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds)
    assert max(abs(c.s_ddot) for c in cmds) <= path.tangential_acceleration * (1 + 1e-9)


def test_limits_scale_with_configuration() -> None:
    lim = TimingLimits(
        max_linear_velocity=0.1,
        max_angular_velocity=0.5,
        max_linear_acceleration=0.3,
        max_angular_acceleration=1.0,
        max_jerk=3.0,
    )
    ps = [[0.4, 0.0, 0.3], [0.6, 0.2, 0.35], [0.45, 0.42, 0.25]]
    qs = [Q_DOWN, rotated([0, 0, 0.9]), rotated([0.5, 0, 0.6])]
    path = PosePath.from_waypoints(np.hstack([ps, qs]), lim)
    timing = PathTiming(lim)
    timing.set_path(path)
    cmds = run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds, lim)


# ----------------------------------------------------------------------------- replacement
def shifted_remainder(path: PosePath, s0: float, offset: float = 0.04) -> PosePath:
    """The rest of `path` from a little before s0, moved sideways (C2) from 5 cm after s0."""
    sig = np.linspace(max(0.0, s0 - 0.02), path.length, 300)
    poses = [path.evaluate(s) for s in sig]
    pos = np.array([p for p, *_ in poses])
    quats = np.array([q for _, q, *_ in poses])
    u = np.clip((sig - s0 - 0.05) / 0.2, 0.0, 1.0)
    smooth = u**3 * (10 - 15 * u + 6 * u**2)
    return PosePath.from_samples(pos + offset * smooth[:, None] * np.array([0, 0, 1.0]), quats, LIM)


def straight_path(length: float = 0.6, sign: float = 1.0) -> PosePath:
    q0, q1 = sign * Q_DOWN, sign * rotated([0, 0, 0.5])
    W = np.array([[0.3, -0.2, 0.3, *q0], [0.3 + length, 0.1, 0.35, *q1]])
    return PosePath.from_waypoints(W, LIM)


def assert_continuous(before: CartesianCommand, after: CartesianCommand) -> None:
    assert np.linalg.norm(after.position - before.position) < 1e-3
    assert quat_angle(after.quat, before.quat) < 1e-2
    assert float(after.quat @ before.quat) > 0.0  # sign continuous over the switch
    assert np.linalg.norm(after.lin_vel - before.lin_vel) < 1e-2
    assert np.linalg.norm(after.ang_vel - before.ang_vel) < 1e-2 / 0.25


@pytest.mark.parametrize(
    "make_b", ["shifted_remainder", "fresh_from_command", "same_path", "same_path_negated_quats"]
)
def test_replacement_mid_motion_is_continuous(make_b: str) -> None:
    a = straight_path()
    timing = PathTiming(LIM)
    timing.set_path(a)
    cmds = [timing.step() for _ in range(1300)]
    now = cmds[-1]
    assert now.s_dot > 0.9 * LIM.max_linear_velocity  # moving at speed
    if make_b == "shifted_remainder":
        b = shifted_remainder(a, now.s)
    elif make_b == "fresh_from_command":
        # a new straight path starting at the command, same direction, further than A's goal
        direction = a.evaluate(now.s, 1.0)
        goal_p = now.position + 0.5 * direction[2]
        goal_q = quat_multiply(quat_from_rotvec(0.5 * direction[3]), now.quat)
        b = PosePath.from_waypoints(
            np.vstack([np.r_[now.position, now.quat], np.r_[goal_p, goal_q]]), LIM
        )
    elif make_b == "same_path":
        b = a
    else:
        b = straight_path(sign=-1.0)
    timing.set_path(b)
    rest = run(timing)
    assert_continuous(now, rest[0])
    assert rest[0].s_dot == pytest.approx(now.s_dot, abs=1e-2)
    assert_within_limits(cmds[-50:] + rest)
    assert_arrives(rest, b)
    if make_b.startswith("same_path"):  # replacing a path by itself changes nothing
        ref = PathTiming(LIM)
        ref.set_path(a)
        ref_cmds = run(ref)
        assert len(ref_cmds) == len(cmds) + len(rest)
        for c, r in zip(cmds + rest, ref_cmds, strict=True):
            assert np.linalg.norm(c.position - r.position) < 1e-9


def test_replacement_with_a_sideways_path_projects_the_velocity() -> None:
    a = straight_path()
    timing = PathTiming(LIM)
    timing.set_path(a)
    for _ in range(1300):
        now = timing.step()
    # B starts at the command and leaves at 90 degrees: the speed along B starts near zero
    normal = np.cross(now.lin_vel, [0.0, 0.0, 1.0])
    side = np.r_[now.position + 0.3 * normal / np.linalg.norm(normal), now.quat]
    b = PosePath.from_waypoints(np.vstack([np.r_[now.position, now.quat], side]), LIM)
    timing.set_path(b)
    first = timing.step()
    assert first.s_dot < 0.05 * now.s_dot + 1e-3
    rest = [first, *run(timing)]
    assert_arrives(rest, b)
    assert timing.errors == 0


def test_replacement_with_a_goal_inside_the_stopping_distance() -> None:
    """B ends 2 cm ahead while moving at full speed: overshoot along its tangent, come back."""
    a = straight_path()
    timing = PathTiming(LIM)
    timing.set_path(a)
    cmds = [timing.step() for _ in range(1300)]
    now = cmds[-1]
    _, _, tp, tw, _, _ = a.evaluate(now.s, 1.0)
    goal = np.r_[now.position + 0.02 * tp, quat_multiply(quat_from_rotvec(0.02 * tw), now.quat)]
    b = PosePath.from_waypoints(np.vstack([np.r_[now.position, now.quat], goal]), LIM)
    timing.set_path(b)
    rest = run(timing)
    assert max(c.s for c in rest) > b.length + 0.01  # it did overshoot
    assert_continuous(now, rest[0])
    assert_within_limits(cmds[-50:] + rest)
    assert_arrives(rest, b)
    assert timing.errors == 0


def test_replacement_after_done_and_before_steps() -> None:
    timing = PathTiming(LIM)
    a = straight_path(0.2)
    timing.set_path(a)
    run(timing)
    b = PosePath.from_waypoints(
        np.vstack([a.end_pose, np.r_[a.end_pose[:3] + np.array([0, 0.1, 0]), a.end_pose[3:]]]), LIM
    )
    timing.set_path(b)
    assert not timing.done
    cmds = run(timing)
    assert_arrives(cmds, b)
    assert cmds[0].s < 1e-6
    fresh = PathTiming(LIM)
    fresh.set_path(b)
    fresh.set_path(a)  # no command yet: starts a at rest at s = 0
    assert fresh.step().s < 1e-6


# ----------------------------------------------------------------------------- errors
class _FailingRuckig:
    def update(self, inp: object, out: object) -> Result:
        return Result.ErrorInvalidInput


def test_stop_brakes_to_rest_on_the_path_within_limits() -> None:
    """stop() mid-motion: the command keeps to the path, slows to rest within the Cartesian
    limits, and then holds; set_path afterwards moves on again."""
    path = zigzag_path()
    timing = PathTiming(LIM, DT)
    timing.set_path(path)
    cmds = [timing.step() for _ in range(400)]
    moving = cmds[-1]
    assert moving.s_dot > 0.05 and not moving.done
    timing.stop()
    assert timing.stopping
    cmds += run(timing)
    end = cmds[-1]
    assert end.done and end.s_dot == 0.0 and end.s < path.length
    assert end.s > moving.s  # it brakes forward along the path, it does not reverse
    assert_within_limits(cmds)
    s = np.array([c.s for c in cmds])
    assert np.all(np.diff(s) >= -1e-12)
    p, *_ = path.evaluate(end.s, 0.0, 0.0, path.piece_of(end.s))
    assert np.linalg.norm(end.position - p) < 1e-12  # on the path
    held = [timing.step() for _ in range(50)]
    assert all(np.array_equal(h.position, end.position) for h in held)
    timing.set_path(path)  # moving on again
    assert not timing.stopping
    assert_arrives(run(timing), path)


def test_ruckig_error_holds_the_last_command() -> None:
    timing = PathTiming(LIM)
    timing.set_path(straight_path())
    for _ in range(500):
        last = timing.step()
    timing._ruckig = _FailingRuckig()  # type: ignore[assignment]
    held = [timing.step() for _ in range(3)]
    assert timing.errors == 3
    for h in held:
        assert np.array_equal(h.position, last.position) and np.array_equal(h.quat, last.quat)
        assert np.linalg.norm(h.lin_vel) == 0.0 and h.s == last.s and not h.done
        assert np.all(np.isfinite(h.position))


def test_misuse_is_rejected() -> None:
    timing = PathTiming(LIM)
    with pytest.raises(RuntimeError):
        timing.step()
    other = TimingLimits(max_linear_velocity=0.1)
    with pytest.raises(ValueError, match="TimingLimits"):
        timing.set_path(
            PosePath.from_waypoints(np.array([[0, 0, 0, *Q_DOWN], [0.1, 0, 0, *Q_DOWN]]), other)
        )
    with pytest.raises(ValueError):
        PathTiming(LIM, dt=0.0)


# ----------------------------------------------------------------------------- cost
@pytest.mark.timing
def test_step_cost() -> None:
    timing = PathTiming(LIM)
    timing.set_path(arc_path())
    for _ in range(50):
        timing.step()
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        timing.step()
    mean_us = (time.perf_counter() - t0) / n * 1e6
    t0 = time.perf_counter()
    for _ in range(20):
        timing.set_path(timing.path)
    set_us = (time.perf_counter() - t0) / 20 * 1e6
    print(f"\nPathTiming.step: {mean_us:.1f} us per step (mean of {n}); set_path {set_us:.0f} us")
    assert not timing.done  # the 2000 steps were all real motion steps
    assert mean_us < 500.0


def test_a_lagging_tcp_slows_the_command_and_it_waits_then_moves_on() -> None:
    """A TCP held back past lag_stop: the command brakes to (almost) rest on the path within
    the Cartesian limits, with no Ruckig error, and waits; at lag_slow's halfway it moves at
    most half the cap; with the TCP back on it, it moves on and arrives."""
    path = zigzag_path()
    timing = PathTiming(LIM, DT)
    timing.set_path(path)
    cmds = [timing.step() for _ in range(400)]
    assert cmds[-1].s_dot > 0.05
    for _ in range(1500):
        timing.follow_lag(LIM.lag_stop + 0.01)
        cmds.append(timing.step())
    waiting = cmds[-1]
    assert waiting.s_dot < 2e-4 and not waiting.done and timing.errors == 0
    assert_within_limits(cmds)
    for _ in range(3000):
        timing.follow_lag(0.5 * (LIM.lag_slow + LIM.lag_stop))
        cmds.append(timing.step())
    assert 0.01 < cmds[-1].s_dot <= 0.5 * path.speed_cap(cmds[-1].s, path.piece_of(cmds[-1].s))
    timing.follow_lag(0.0)
    cmds += run(timing)
    assert_arrives(cmds, path)
    assert_within_limits(cmds)
    assert timing.errors == 0
