"""PosePath geometry (waypoints, samples, derivatives, projection, caps) and quaternion helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from controller.pose_path import PosePath
from controller.quaternion import (
    matrix_to_quat,
    quat_angle,
    quat_conjugate,
    quat_from_rotvec,
    quat_make_continuous,
    quat_multiply,
    quat_normalize,
    quat_slerp,
    quat_to_matrix,
    quat_to_rotvec,
    wxyz_to_xyzw,
    xyzw_to_wxyz,
)
from controller.robot_config import TimingLimits

LIM = TimingLimits()
Q_DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # TCP pointing down


def rotated(rotvec: list[float], q: np.ndarray = Q_DOWN) -> np.ndarray:
    return quat_multiply(quat_from_rotvec(rotvec), q)


def zigzag() -> np.ndarray:
    """4 waypoints, ~0.3 m segments, 30-60 degree orientation changes, sharp corners."""
    ps = [[0.40, 0.00, 0.30], [0.60, 0.20, 0.35], [0.45, 0.42, 0.25], [0.70, 0.50, 0.42]]
    qs = [Q_DOWN, rotated([0, 0, 0.6]), rotated([0.5, 0, 0.6]), rotated([0.5, 0.7, 0.0])]
    return np.hstack([ps, qs])


def arc(radius: float = 0.15, n: int = 200, turn: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
    th = np.linspace(0.0, math.pi, n)
    pos = np.stack([0.5 + radius * np.cos(th), radius * np.sin(th), 0.3 + 0.05 * th / math.pi], 1)
    quats = np.array([rotated([0.0, 0.3 * t, turn * t]) for t in th])
    return pos, quats


def rand_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    return quat_normalize(rng.normal(size=(n, 4)))


# ----------------------------------------------------------------------------- quaternions
def test_quaternion_helpers_match_scipy() -> None:
    rng = np.random.default_rng(0)
    a, b = rand_quats(rng, 50), rand_quats(rng, 50)
    ra = Rotation.from_quat(a, scalar_first=True)
    rb = Rotation.from_quat(b, scalar_first=True)
    prod = (ra * rb).as_quat(scalar_first=True)
    ab = quat_multiply(a, b)
    assert np.allclose(np.abs(np.sum(ab * prod, axis=1)), 1.0, atol=1e-12)
    assert np.allclose(quat_to_matrix(a), ra.as_matrix(), atol=1e-12)
    back = matrix_to_quat(ra.as_matrix())
    assert np.allclose(np.abs(np.sum(back * a, axis=1)), 1.0, atol=1e-12)
    assert np.all(back[:, 0] >= 0.0)
    assert np.allclose(quat_angle(a, b), (ra.inv() * rb).magnitude(), atol=1e-9)
    assert np.allclose(quat_angle(a, -b), quat_angle(a, b))
    assert np.allclose(quat_to_rotvec(a), ra.as_rotvec(), atol=1e-9)
    assert np.allclose(quat_to_rotvec(-a), ra.as_rotvec(), atol=1e-9)
    r = rng.normal(size=(50, 3))
    assert np.allclose(
        quat_to_matrix(quat_from_rotvec(r)), Rotation.from_rotvec(r).as_matrix(), atol=1e-12
    )
    assert np.allclose(quat_from_rotvec(np.zeros(3)), [1, 0, 0, 0])
    assert np.allclose(quat_multiply(a, quat_conjugate(a)), [1, 0, 0, 0], atol=1e-12)
    assert np.allclose(wxyz_to_xyzw(a), ra.as_quat())
    assert np.allclose(xyzw_to_wxyz(ra.as_quat()), a)
    assert np.allclose(xyzw_to_wxyz(wxyz_to_xyzw(a)), a)


def test_slerp_matches_scipy_and_takes_shortest_arc() -> None:
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 1.0, 11)
    for q0, q1 in zip(rand_quats(rng, 20), rand_quats(rng, 20), strict=True):
        ref = Slerp([0.0, 1.0], Rotation.from_quat(np.stack([q0, q1]), scalar_first=True))(t)
        ours = quat_slerp(q0, q1, t)
        assert ours.shape == (11, 4)
        assert np.allclose(quat_angle(ours, ref.as_quat(scalar_first=True)), 0.0, atol=1e-7)
        assert np.allclose(ours[0], q0)
        # shortest arc: the interpolant never turns more than the angle between the ends
        total = quat_angle(q0, q1)
        assert np.all(quat_angle(q0, ours) <= total + 1e-9)
        assert np.allclose(quat_slerp(q0, -q1, t), ours)
    assert np.allclose(quat_slerp(Q_DOWN, Q_DOWN, 0.5), Q_DOWN)


def test_make_continuous() -> None:
    rng = np.random.default_rng(2)
    q = quat_slerp(rand_quats(rng, 1)[0], rand_quats(rng, 1)[0], np.linspace(0, 1, 30))
    flipped = q * np.where(rng.random(30) < 0.5, -1.0, 1.0)[:, None]
    fixed = quat_make_continuous(flipped)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) > 0)
    assert np.allclose(np.abs(np.sum(fixed * q, axis=1)), 1.0)


# ----------------------------------------------------------------------------- waypoints
def test_waypoints_reproduce_lines_and_slerp() -> None:
    W = zigzag()
    path = PosePath.from_waypoints(W, LIM)
    assert path.n_pieces == 3  # every corner of the zig-zag is sharp
    assert len(path.stops) == 3 and path.stops[-1] == path.length
    starts = (0.0, *path.stops[:-1])
    for i in range(3):
        for t in np.linspace(0.0, 1.0, 97):
            s = starts[i] + t * (path.stops[i] - starts[i])
            p, q, *_ = path.evaluate(s, piece=i)
            p_ref = (1 - t) * W[i, :3] + t * W[i + 1, :3]
            q_ref = quat_slerp(W[i, 3:], W[i + 1, 3:], t)
            assert np.linalg.norm(p - p_ref) < 1e-4
            assert quat_angle(q, q_ref) < 1e-3
            assert abs(np.linalg.norm(q) - 1.0) < 1e-12
    assert np.allclose(path.end_pose[:3], W[-1, :3], atol=1e-12)
    assert quat_angle(path.end_pose[3:], W[-1, 3:]) < 1e-9
    assert np.allclose(path.start_pose[:3], W[0, :3], atol=1e-12)


def test_waypoint_lengths_are_scaled_arc_length() -> None:
    W = zigzag()
    path = PosePath.from_waypoints(W, LIM)
    rho = LIM.max_linear_velocity / LIM.max_angular_velocity
    seg = np.hypot(
        np.linalg.norm(np.diff(W[:, :3], axis=0), axis=1), rho * quat_angle(W[:-1, 3:], W[1:, 3:])
    )
    assert np.allclose(path.stops, np.cumsum(seg), atol=1e-12)
    assert path.rho == pytest.approx(rho)


def test_small_corner_is_passed_smoothly() -> None:
    a = math.radians(3.0)
    W = np.array(
        [
            [0.0, 0.0, 0.0, *Q_DOWN],
            [0.3, 0.0, 0.0, *Q_DOWN],
            [0.3 + 0.3 * math.cos(a), 0.3 * math.sin(a), 0.0, *Q_DOWN],
        ]
    )
    path = PosePath.from_waypoints(W, LIM)
    assert path.n_pieces == 1
    d = np.array([math.cos(a), math.sin(a), 0.0])
    for s in np.linspace(0.0, path.length, 2001):
        p = path.evaluate(s)[0]
        r = p - W[1, :3]
        dev = abs(p[1]) if p[0] <= 0.3 else np.linalg.norm(r - (r @ d) * d)
        assert dev < 1e-4
    sharp = PosePath.from_waypoints(W, LIM, stop_angle=math.radians(2.0))
    assert sharp.n_pieces == 2


def test_pure_rotation_segment() -> None:
    W = np.array([[0.5, 0.0, 0.3, *Q_DOWN], [0.5, 0.0, 0.3, *rotated([0, 0, 1.0])]])
    path = PosePath.from_waypoints(W, LIM)
    assert path.length == pytest.approx(path.rho * 1.0)
    _, _, v, w, _, _ = path.evaluate(0.5 * path.length, 1.0)
    assert np.linalg.norm(v) < 1e-9
    assert np.allclose(w, [0.0, 0.0, 1.0 / path.rho], atol=1e-6)


# ----------------------------------------------------------------------------- derivatives
def coarse_rotation_path() -> PosePath:
    """Few samples over a large rotation: the spline's |Q| varies, exercising its derivative."""
    th = np.linspace(0.0, 2.5, 6)
    pos = np.stack([0.4 + 0.1 * th, 0.05 * th**2, 0.3 + 0 * th], 1)
    return PosePath.from_samples(pos, np.array([rotated([0.2 * t, 0.0, t]) for t in th]), LIM)


@pytest.mark.parametrize("kind", ["waypoints", "samples", "coarse"])
def test_derivatives_match_finite_differences(kind: str) -> None:
    if kind == "waypoints":
        path = PosePath.from_waypoints(zigzag(), LIM)
    elif kind == "samples":
        path = PosePath.from_samples(*arc(), LIM)
    else:
        path = coarse_rotation_path()
    h = 1e-5
    rng = np.random.default_rng(3)
    for s in rng.uniform(0.02, path.length - 0.02, 40):
        piece = path.piece_of(s)
        sd, sdd = 0.2, -0.3
        _, _, v, w, a, al = path.evaluate(s, sd, sdd, piece)
        pm, qm, vm, wm, *_ = path.evaluate(s - h, sd, sdd, piece)
        pp, qp, vp, wp, *_ = path.evaluate(s + h, sd, sdd, piece)
        assert np.allclose(v, (pp - pm) / (2 * h) * sd, atol=1e-6)
        w_fd = quat_to_rotvec(quat_multiply(qp, quat_conjugate(qm))) / (2 * h) * sd
        assert np.allclose(w, w_fd, atol=1e-5)
        # a = p' s_ddot + p'' s_dot^2 (and likewise for the angular part)
        a_fd = (vp - vm) / (2 * h) * sd + v / sd * sdd
        al_fd = (wp - wm) / (2 * h) * sd + w / sd * sdd
        assert np.allclose(a, a_fd, atol=1e-4)
        assert np.allclose(al, al_fd, atol=1e-4)
        # unit speed in the scaled metric: |X'| = 1 (within an interval only at the knots' scale
        # for coarse samples; the speed cap accounts for the excess)
        speed = math.sqrt(v @ v + path.rho**2 * (w @ w)) / sd
        assert speed == pytest.approx(1.0, abs=2e-3 if kind != "coarse" else 1e-2)


# ----------------------------------------------------------------------------- samples
def test_from_samples_reproduces_samples() -> None:
    pos, quats = arc()
    path = PosePath.from_samples(pos, quats, LIM)
    assert path.n_pieces == 1 and path.stops == (path.length,)
    for p_i, q_i in zip(pos, quats, strict=True):
        s = path.project(p_i, q_i)
        p, q, *_ = path.evaluate(s)
        assert np.linalg.norm(p - p_i) < 1e-6
        assert quat_angle(q, q_i) < 1e-6
    # between the samples the spline stays on the circle
    for s in np.linspace(0.0, path.length, 1001):
        p = path.evaluate(s)[0]
        assert abs(np.hypot(p[0] - 0.5, p[1]) - 0.15) < 1e-6
    assert np.allclose(path.end_pose[:3], pos[-1], atol=1e-12)
    assert np.allclose(path.start_pose[:3], pos[0], atol=1e-12)


@pytest.mark.parametrize("tangent", [False, True])
def test_spline_is_scipys_cubic_spline(tangent: bool) -> None:
    """The compiled spline (controller.spline_kernels) is scipy's CubicSpline to the last bit,
    with the start tangent clamped (a re-plan) or not-a-knot ends; s must increase strictly."""
    pos, quats = arc(n=40)
    d = np.random.default_rng(3).normal(size=7) if tangent else None
    path = PosePath.from_samples(pos, quats, LIM, refine=1, start_tangent=d)
    (s, c) = path._splines[0]
    X = np.hstack([pos, quat_make_continuous(quats / np.linalg.norm(quats, axis=1)[:, None])])
    ref = CubicSpline(s, X, axis=0, bc_type="not-a-knot" if d is None else ((1, d), "not-a-knot"))
    assert np.array_equal(c, ref.c)
    assert np.array_equal(path._coef, np.transpose(ref.c, (1, 0, 2)))
    with pytest.raises(ValueError, match="strictly increasing"):
        PosePath([(np.r_[0.0, 1.0, 1.0, 2.0], X[:4])], LIM)


def test_from_samples_accepts_sign_flips() -> None:
    pos, quats = arc(n=60)
    flipped = quats * np.where(np.arange(60) % 3 == 0, -1.0, 1.0)[:, None]
    a = PosePath.from_samples(pos, quats, LIM)
    b = PosePath.from_samples(pos, flipped, LIM)
    assert b.length == pytest.approx(a.length, rel=1e-9)
    for s in np.linspace(0.0, a.length, 50):
        assert quat_angle(a.evaluate(s)[1], b.evaluate(s)[1]) < 1e-9


# ----------------------------------------------------------------------------- projection
def example_path(kind: str) -> PosePath:
    """The zig-zag through waypoints, or the arc through samples."""
    return (
        PosePath.from_waypoints(zigzag(), LIM)
        if kind == "waypoints"
        else PosePath.from_samples(*arc(), LIM)
    )


@pytest.mark.parametrize("kind", ["waypoints", "samples"])
def test_project_inverts_evaluate(kind: str) -> None:
    path = example_path(kind)
    rng = np.random.default_rng(4)
    for s in np.concatenate([[0.0, path.length, *path.stops], rng.uniform(0, path.length, 60)]):
        p, q, *_ = path.evaluate(s)
        assert path.project(p, q) == pytest.approx(s, abs=1e-7)
        assert path.project(p, -q) == pytest.approx(s, abs=1e-7)


@pytest.mark.parametrize("kind", ["waypoints", "samples"])
def test_poses_at_once_match_evaluate(kind: str) -> None:
    path = example_path(kind)  # waypoints: several pieces, the stops between them
    rng = np.random.default_rng(5)
    s = np.concatenate([[0.0, path.length, -0.01, path.length + 0.01], path.stops,
                        np.nextafter(np.array(path.stops), -1.0),
                        rng.uniform(0, path.length, 200)])  # fmt: skip
    got = path.poses(s)
    want = np.array([np.concatenate(path.evaluate(u)[:2]) for u in s])
    assert got.shape == (len(s), 7)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", ["waypoints", "samples"])
def test_project_from_a_guess(kind: str) -> None:
    path = example_path(kind)
    rng = np.random.default_rng(5)
    for s in rng.uniform(0, path.length, 40):
        p, q, *_ = path.evaluate(s)
        # a guess within a grid step (a 1e-4 error, as from a re-plan's shared part) refines
        assert path.project(p, q, near=s + 1e-4) == pytest.approx(s, abs=1e-7)
        # a wrong guess: the pose is far from the path there, so the whole grid is searched
        assert path.project(p, q, near=(s + 0.5 * path.length) % path.length) == pytest.approx(
            s, abs=1e-7
        )


def test_pickled_path_is_the_same_path() -> None:
    import pickle

    for path in (example_path("waypoints"), example_path("samples")):
        back = pickle.loads(pickle.dumps(path))
        assert back.length == path.length and back.stops == path.stops
        for s in np.linspace(0.0, path.length, 23):
            for a, b in zip(path.evaluate(s, 0.3, 0.2), back.evaluate(s, 0.3, 0.2), strict=True):
                assert np.array_equal(a, b)
            assert back.speed_cap(s) == path.speed_cap(s)
            p, q, *_ = path.evaluate(s)
            assert back.project(p, q) == path.project(p, q)
        s = np.linspace(-0.01, path.length + 0.01, 101)  # (its arrays are read-only)
        assert np.array_equal(back.poses(s), path.poses(s))


def test_project_off_path_finds_nearest_point() -> None:
    W = np.array([[0.0, 0.0, 0.0, *Q_DOWN], [0.5, 0.0, 0.0, *Q_DOWN]])
    path = PosePath.from_waypoints(W, LIM)
    assert path.project([0.2137, 0.03, -0.02], Q_DOWN) == pytest.approx(0.2137, abs=1e-9)
    assert path.project([-0.1, 0.0, 0.0], Q_DOWN) == pytest.approx(0.0, abs=1e-12)
    assert path.project([0.7, 0.1, 0.0], Q_DOWN) == pytest.approx(0.5, abs=1e-12)


# ----------------------------------------------------------------------------- caps
def test_curvature_caps_speed() -> None:
    radius = 0.05
    pos, _ = arc(radius=radius, n=200)
    pos[:, 2] = 0.3
    quats = np.tile(Q_DOWN, (200, 1))
    path = PosePath.from_samples(pos, quats, LIM)
    _, cap = path.cap_grid
    v_expected = math.sqrt(0.5 * LIM.max_linear_acceleration * radius)
    assert np.median(cap) == pytest.approx(v_expected, rel=0.02)
    assert path.speed_cap(0.5 * path.length) <= v_expected * 1.02
    straight = PosePath.from_waypoints(zigzag(), LIM)
    assert np.allclose(straight.cap_grid[1], LIM.max_linear_velocity)
    assert straight.tangential_acceleration == pytest.approx(0.5)
    # the tangential share is what is left of the tighter of the two budgets
    lim = TimingLimits(max_angular_acceleration=10.0)
    assert PosePath.from_waypoints(zigzag(), lim).tangential_acceleration == pytest.approx(0.5)
    lim = TimingLimits(max_linear_acceleration=5.0)
    tight = PosePath.from_waypoints(zigzag(), lim, normal_share=0.25)
    assert tight.tangential_acceleration == pytest.approx(0.75 * 4.0 * 0.25)


def test_lookahead_lowers_the_cap_before_a_curve() -> None:
    n = 400
    x = np.linspace(0.0, 0.4, n // 2)
    th = np.linspace(0.0, math.pi / 2, n // 2)[1:]
    pos = np.concatenate(
        [
            np.stack([x, 0 * x, 0 * x], 1),
            np.stack([0.4 + 0.04 * np.sin(th), 0.04 - 0.04 * np.cos(th), 0 * th], 1),
        ]
    )
    path = PosePath.from_samples(pos, np.tile(Q_DOWN, (len(pos), 1)), LIM)
    s_curve = path.project(pos[n // 2], Q_DOWN)
    assert path.speed_cap(0.0) == pytest.approx(LIM.max_linear_velocity)
    low = path.speed_cap(s_curve + 0.02)
    assert low < 0.2
    assert path.speed_cap(s_curve - 0.9 * path.lookahead) <= low + 1e-9


# ----------------------------------------------------------------------------- validation
def test_validation() -> None:
    W = zigzag()
    with pytest.raises(ValueError, match="shape"):
        PosePath.from_waypoints(W[:, :6], LIM)
    with pytest.raises(ValueError, match="at least 2"):
        PosePath.from_waypoints(W[:1], LIM)
    bad = W.copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="row 2"):
        PosePath.from_waypoints(bad, LIM)
    bad = W.copy()
    bad[1, 3:] *= 1.1
    with pytest.raises(ValueError, match="row 1"):
        PosePath.from_waypoints(bad, LIM)
    near = W.copy()
    near[1, 3:] *= 1.0005
    path = PosePath.from_waypoints(near, LIM)
    assert abs(np.linalg.norm(path.evaluate(path.stops[0])[1]) - 1.0) < 1e-12
    with pytest.raises(ValueError, match="zero length"):
        PosePath.from_waypoints(np.vstack([W[0], W[0]]), LIM)
    pos, quats = arc(n=20)
    with pytest.raises(ValueError, match="quaternions"):
        PosePath.from_samples(pos, quats[:-1], LIM)
    with pytest.raises(ValueError, match="shape"):
        PosePath.from_samples(pos[:, :2], quats, LIM)
    with pytest.raises(ValueError, match="row 5"):
        PosePath.from_samples(pos, np.where(np.arange(20)[:, None] == 5, 0.0, quats), LIM)
    # duplicates are dropped rather than breaking the spline
    dup = PosePath.from_waypoints(np.vstack([W[0], W[0], W[1]]), LIM)
    assert dup.n_pieces == 1


def test_path_is_immutable() -> None:
    path = PosePath.from_waypoints(zigzag(), LIM)
    with pytest.raises(AttributeError):
        path.length = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        path.end_pose[0] = 1.0
    _, cap = path.cap_grid
    with pytest.raises(ValueError):
        cap[0] = 0.0


def test_scaled_steps_are_the_numpy_formula_bit_for_bit() -> None:
    """The compiled steps (controller.spline_kernels.step_parts) are sqrt(|dp|^2 +
    (rho quat_angle)^2) to the last bit, NaN where a quaternion is zero: the recorded
    demonstrations depend on them."""
    from controller.pose_path import _scaled_steps

    rng = np.random.default_rng(1)
    for trial in range(60):
        n = int(rng.integers(2, 200))
        p = np.cumsum(rng.normal(scale=[1e-4, 1e-2, 1.0][trial % 3], size=(n, 3)), axis=0)
        q = rand_quats(rng, n) if trial % 2 else quat_make_continuous(
            quat_normalize(np.cumsum(rng.normal(scale=0.01, size=(n, 4)), axis=0) + [1, 0, 0, 0])
        )  # fmt: skip
        if trial % 7 == 0:
            q[rng.integers(0, n)] = 0.0
        rho = float(rng.uniform(0.1, 1.0))
        dp = np.linalg.norm(np.diff(p, axis=0), axis=1)
        want = np.sqrt(dp**2 + (rho * np.asarray(quat_angle(q[:-1], q[1:]))) ** 2)
        assert np.array_equal(_scaled_steps(p, q, rho), want, equal_nan=True)
