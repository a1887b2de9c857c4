"""Robot demonstrations: configs, scripted motions, scene objects, recordings.

The recordings run the real controller closed-loop in MuJoCo; each skill is recorded ONCE per test
session (module fixtures) and the expensive tests are marked `slow`.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
import pytest
import yaml

from app.demos_cli import demos_main
from app.model_cli import PRETRAINED_DIR
from app.record_demos import (
    MIN_CLEARANCE,
    DemoRecordingError,
    Recording,
    check_timing,
    record_skill_detailed,
)
from controller.quaternion import quat_angle, quat_conjugate, quat_multiply, quat_to_matrix
from model.config_io import CONFIG_DIR, ConfigError
from model.dataset import load_dataset
from model.skill_config import SkillConfig, load_skill
from sim.demo_config import GraspDemos, PourDemos, demo_parts
from sim.demo_motion import (
    OrientationKeys,
    PositionTrack,
    min_jerk,
    plan_demo,
    quintic_through,
    side_rotation,
)
from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import OBJECT_LIFT, build_scene

SKILLS = CONFIG_DIR / "skills"
# make test runs the untimed tests on two pytest-xdist workers: this file stays on one, so that
# each skill is recorded once
pytestmark = pytest.mark.xdist_group("recorded_demos")


def _skill_data(name: str) -> dict:
    return yaml.safe_load((SKILLS / f"{name}.yaml").read_text())


def _skill(data: dict) -> SkillConfig:
    return SkillConfig.model_validate(data)


# ============================================================================ configs (fast)
@pytest.mark.parametrize("name", ["grasp", "pour"])
def test_shipped_skill_configs_validate(name):
    data = _skill_data(name)
    assert {"scene", "demos", "model", "training"} <= data.keys()  # every part written out
    assert (data["position_dim"], data["orientation_dim"]) == (3, 4)
    scene, demos = demo_parts(load_skill(name))
    if name == "grasp":
        assert isinstance(demos, GraspDemos) and demos.count >= 8
        assert scene.object(demos.target).kind == "can"
    else:
        assert isinstance(demos, PourDemos) and len(demos.groups) == 3 and demos.count >= 5
        kinds = sorted(o.kind for o in scene.objects)
        assert kinds == ["can"] * 3 + ["cup"] * 3
        assert demos.pour.tilt_deg >= 90


def _mutate(data: dict, path: str, value) -> dict:
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return data


_DELETE = object()


@pytest.mark.parametrize(
    ("name", "path", "value", "expect"),
    [
        ("grasp", "demos.bogus", 1, "demos.bogus: unknown key"),
        ("grasp", "demos.count", 0, "demos.count: Input should be greater than or equal to 1"),
        ("grasp", "demos.timing.speed", float("nan"), "demos.timing.speed: must be a finite"),
        ("grasp", "demos.target", "nothing", "demos.target: no object named 'nothing'"),
        ("grasp", "demos.grasp.height", 0.155, "demos.grasp.height: 0.155 m does not fit"),
        ("grasp", "demos.type", _DELETE, "demos.type: must be one of grasp, pour"),
        ("grasp", "scene.objects.0.radius", -0.01, "scene.objects[0].radius"),
        ("grasp", "scene.objects.0.position", [2.0, 0.0], "not on the table"),
        ("pour", "demos.groups.1.cup", "can0", "demos.groups[1].cup: 'can0' is a can"),
        ("pour", "scene.objects.1.position", [0.29, 0.24], "can1 and can0 are"),
        ("pour", "demos.pour.tilt_deg", 60, "demos.pour.tilt_deg: Input should be greater"),
        ("pour", "demos.carry.tilt_from", 0.3, "demos.carry: need rotate[0]"),
        ("pour", "demos.groups.2.start", [0.6, 0.2, 0.05], "groups[2].start: start: height 0.05 m"),
        ("pour", "demos.groups.0.start", _DELETE, "demos.start.centres: needed for the groups"),
        ("grasp", "demos.start.centres", [], "demos.start.centres: at least one start"),
    ],
)
def test_bad_demo_config_names_file_key_reason(name, path, value, expect):
    data = _mutate(_skill_data(name), path, value)
    with pytest.raises(ConfigError) as err:
        demo_parts(_skill(data))
    msg = str(err.value)
    assert msg.startswith(f"configs/skills/{name}.yaml: "), msg
    assert expect in msg, msg
    assert "\n" not in msg


def test_demo_timing_must_stay_within_the_robot_limits(robot_cfg):
    data = _mutate(_skill_data("grasp"), "demos.timing.speed", 0.24)  # x 1.15 jitter > 0.25
    _, demos = demo_parts(_skill(data))
    with pytest.raises(ConfigError, match=r"grasp.yaml: demos.timing.speed: 0.276 .* exceeds"):
        check_timing(demos, robot_cfg, "configs/skills/grasp.yaml")


def test_toy_skill_is_not_a_robot_skill():
    skill = SkillConfig(name="toy", position_dim=2, orientation_dim=3)
    with pytest.raises(ConfigError, match=r"toy\.yaml: position_dim: robot demos record 3-D"):
        demo_parts(skill)


# ============================================================================ motions (fast)
def test_min_jerk_spline_passes_via_points_and_starts_and_ends_at_rest():
    times = np.array([0.0, 1.0, 2.5])
    pts = np.array([[0.0, 0.0, 0.0], [0.2, 0.1, 0.05], [0.3, -0.1, 0.0]])
    v_end = np.array([0.1, 0.0, 0.0])
    sp = quintic_through(times, pts, None, v_end)
    np.testing.assert_allclose(sp(times), pts, atol=1e-12)
    np.testing.assert_allclose(sp(0.0, 1), 0.0, atol=1e-12)
    np.testing.assert_allclose(sp(0.0, 2), 0.0, atol=1e-12)
    np.testing.assert_allclose(sp(2.5, 1), v_end, atol=1e-12)
    np.testing.assert_allclose(sp(2.5, 2), 0.0, atol=1e-12)
    # chained with a straight piece: velocity and acceleration continuous at the join
    tail = quintic_through(np.array([0.0, 1.0]), np.array([pts[-1], pts[-1] + [0.1, 0, 0]]), v_end)
    track = PositionTrack.chain([sp, tail])
    assert track.duration == pytest.approx(3.5)
    t = np.array([2.5 - 1e-6, 2.5 + 1e-6])
    p = track(t)
    assert np.linalg.norm(p[1] - p[0]) / 2e-6 == pytest.approx(0.1, rel=1e-3)
    line = track(np.linspace(2.5, 3.5, 50)) - pts[-1]
    assert np.allclose(line[:, 1:], 0.0, atol=1e-12)  # the straight piece stays on its line
    assert np.all(np.diff(line[:, 0]) >= 0)
    # the profile itself
    u = np.linspace(0, 1, 11)
    assert min_jerk(u)[0] == 0.0 and min_jerk(u)[-1] == 1.0 and np.all(np.diff(min_jerk(u)) > 0)


def test_orientation_keys_slerp_with_minimum_jerk_profile():
    R0 = side_rotation(math.pi / 2, 0.0, -math.pi / 2)
    R1 = side_rotation(math.pi / 2)
    keys = OrientationKeys.from_matrices([0.0, 0.5, 2.0, 3.0], [R0, R0, R1, R1])
    t = np.linspace(0.0, 3.0, 301)
    q = keys(t)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    ang = np.degrees(quat_angle(q[0], q))
    assert np.all(ang[t <= 0.5] < 1e-9) and np.allclose(ang[t >= 2.0], 90.0, atol=1e-6)
    mid = np.degrees(quat_angle(q[0], keys(np.array([1.25]))[0]))
    assert mid == pytest.approx(45.0, abs=1e-6)  # min-jerk is symmetric: half way at half time
    rate = np.degrees(quat_angle(q[:-1], q[1:])) / 0.01
    assert rate[49] < 0.05 and rate[199] < 0.05  # at rest at the keys
    assert rate.max() == pytest.approx(90.0 * 1.875 / 1.5, rel=0.02)  # peak 15/8 x mean
    # the turn is about the approach axis (hand z, horizontal along +y)
    rel = quat_multiply(q[-1], quat_conjugate(q[0]))
    axis = rel[1:] / np.linalg.norm(rel[1:])
    assert abs(abs(axis @ np.array([0.0, 1.0, 0.0])) - 1.0) < 1e-9


def test_side_rotation_is_a_side_grasp_frame():
    R = side_rotation(0.3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [0.0, 0.0, -1.0], atol=1e-12)  # hand x down
    assert abs(R[2, 1]) < 1e-12  # closing direction horizontal


def test_plans_are_seeded_and_varied(robot_cfg):
    scene, spec = demo_parts(load_skill("grasp"))
    a = plan_demo(scene, spec, robot_cfg.timing, 0, 0, 3)
    b = plan_demo(scene, spec, robot_cfg.timing, 0, 0, 3)
    np.testing.assert_array_equal(a.start_pose, b.start_pose)
    pa, qa = a.phases[0].motion.path_samples(0.25)
    pb, qb = b.phases[0].motion.path_samples(0.25)
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(qa, qb)
    others = [
        plan_demo(scene, spec, robot_cfg.timing, 1, 0, 3),
        plan_demo(scene, spec, robot_cfg.timing, 0, 0, 3, attempt=1),
    ]
    for o in others:
        assert np.linalg.norm(o.start_pose[:3] - a.start_pose[:3]) > 1e-4
        assert o.timing.max_linear_velocity != a.timing.max_linear_velocity
    # the path handed to the controller is evenly spaced in scaled arc length
    dth = quat_angle(qa[:-1], qa[1:])
    ds = np.sqrt(np.sum(np.diff(pa, axis=0) ** 2, axis=1) + (0.25 * dth) ** 2)
    assert ds.max() < 0.0045 and ds.min() > 0.0035
    # the script ends at the grasp pose and starts at the start pose
    np.testing.assert_allclose(pa[0], a.start_pose[:3], atol=1e-9)
    np.testing.assert_allclose(pa[-1], a.grasp_pose[:3], atol=1e-9)
    assert quat_angle(qa[-1], a.grasp_pose[3:]) < 1e-6


# ============================================================================ scene (fast)
def test_scene_without_objects_is_unchanged(robot_cfg):
    s = build_scene(robot_cfg)
    assert s.object_names == () and len(s.object_geom_ids) == 0 and s.table_geom_id >= 0
    assert s.model.nmocap == len(s.obstacle_mocap_ids)


def test_scene_objects_are_mocap_cylinders_whose_robot_contacts_are_detected(robot_cfg):
    scene_spec, _ = demo_parts(load_skill("pour"))
    s = build_scene(robot_cfg, objects=scene_spec.objects)
    m = s.model
    assert s.object_names == tuple(o.name for o in scene_spec.objects)
    robot = MujocoPanda(s)
    robot.set_joint_state(np.array(robot_cfg.impedance.posture))
    for k, o in enumerate(scene_spec.objects):
        g = s.object_geom_ids[k]
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
        np.testing.assert_allclose(m.geom_size[g, :2], [o.radius, o.height / 2])
        pos = robot.object_pose(k)[:3]
        np.testing.assert_allclose(pos, [*o.position, OBJECT_LIFT + o.height / 2])
        assert m.body_mocapid[s.object_body_ids[k]] == s.object_mocap_ids[k]
    world = np.concatenate([[s.table_geom_id], s.object_geom_ids])
    assert robot.robot_world_contacts(world) == set()  # nothing touches at rest
    # put can0 where the hand is: MuJoCo reports hand-can contacts
    robot.forward_kinematics()
    tcp = robot.tcp_pose()[:3]
    robot.set_object_pose(0, tcp, np.array([1.0, 0, 0, 0]))
    mujoco.mj_forward(m, robot.data)
    hits = robot.robot_world_contacts(world)
    assert hits and {b for _, b in hits} == {int(s.object_geom_ids[0])}
    # held: no robot contact any more (the carrying fingers must not push on it)
    robot.set_object_held(0, True)
    mujoco.mj_forward(m, robot.data)
    assert robot.robot_world_contacts(world) == set()
    robot.set_object_held(0, False)
    # mocap-vs-static pairs are not collided by MuJoCo: measured by distance
    robot.set_object_pose(0, np.array([0.3, 0.24, 0.07]), np.array([1.0, 0, 0, 0]))
    robot.forward_kinematics()
    assert robot.geom_distance(int(s.object_geom_ids[0]), s.table_geom_id, 0.1) < 0


# ============================================================================ CLI (fast)
def test_demos_cli_bad_input_exits_2_without_output(tmp_path, capsys):
    out = tmp_path / "d.npz"
    cases = [
        (["--skill", "no_such_skill", "--out", str(out)], "no_such_skill.yaml: file not found"),
        (["--skill", "grasp", "--seed", "-1", "--out", str(out)], "--seed: must be"),
        (["--skill", "grasp", "--out", str(tmp_path / "d.txt")], "--out:"),
        (["--skill", "grasp"], "--out"),
        (["--skill", "grasp", "--seed", "x", "--out", str(out)], "--seed"),
    ]
    bad = tmp_path / "bad.yaml"
    data = _skill_data("grasp")
    data["demos"]["grasp"]["height"] = 0.3
    bad.write_text(yaml.safe_dump(data))
    cases.append((["--skill", str(bad), "--out", str(out)], "demos.grasp.height"))
    for argv, expect in cases:
        assert demos_main([*argv, "--quiet"]) == 2, argv
        err = capsys.readouterr().err.strip()
        assert expect in err and "\n" not in err, err
        assert not out.exists()


# ============================================================================ recordings (slow)
_TIMES: dict[str, float] = {}


def _record(skill: SkillConfig, robot_cfg, seed: int = 0) -> Recording:
    t0 = time.perf_counter()
    rec = record_skill_detailed(skill, robot_cfg, seed, progress=False)
    _TIMES[skill.name] = time.perf_counter() - t0
    return rec


@pytest.fixture(scope="module")
def grasp_rec(robot_cfg) -> Recording:
    return _record(load_skill("grasp"), robot_cfg)


@pytest.fixture(scope="module")
def pour_rec(robot_cfg) -> Recording:
    return _record(load_skill("pour"), robot_cfg)


def _check_format(rec: Recording, n_demos: int) -> None:
    ds = rec.dataset
    n = len(ds.demo)
    assert ds.position.shape == (n, 3) and ds.orientation.shape == (n, 4)
    assert ds.time.shape == (n,) and ds.group is not None and ds.group.shape == (n,)
    assert ds.demo.dtype.kind == "i" and ds.group.dtype.kind == "i"
    np.testing.assert_allclose(np.linalg.norm(ds.orientation, axis=1), 1.0, atol=1e-9)
    assert np.all(np.isfinite(ds.position))
    assert list(np.unique(ds.demo)) == list(range(n_demos))
    for k, rows in enumerate(ds.demo_slices()):
        assert np.all(np.diff(rows) == 1)  # each demo is one contiguous block, in order
        np.testing.assert_allclose(ds.time[rows], np.arange(len(rows)) * 0.01, atol=1e-12)
        assert len(np.unique(ds.group[rows])) == 1
        assert rec.reports[k].rows == len(rows)
    assert ds.position[:, 2].min() > 0.05  # the TCP never goes near the table top


def _check_clean(rec: Recording, name: str) -> None:
    w = rec.worst()
    print(
        f"\n{name}: {rec.dataset.n_demos} demos, {len(rec.dataset.demo)} rows, recorded in "
        f"{_TIMES.get(name, float('nan')):.1f} s; worst {w}"
    )
    for r in rec.reports:
        assert r.collisions == 0 and r.contact_steps == 0, r
        assert r.limit_violations == {"joint_position": 0, "joint_velocity": 0, "torque": 0}, r
        assert r.numerical_faults == 0 and r.qp_fallbacks == 0 and r.timing_errors == 0, r
        assert r.min_table_clearance >= MIN_CLEARANCE and r.min_object_clearance >= MIN_CLEARANCE
        assert r.min_held_clearance is None or r.min_held_clearance >= MIN_CLEARANCE
        assert r.min_joint_margin > 0.1 and r.max_velocity_ratio < 0.9
        assert r.max_torque_ratio < 1.0 and r.end_position_error_m < 0.005
        assert r.clean


@pytest.mark.slow
def test_grasp_dataset_format_and_clean(grasp_rec):
    _check_format(grasp_rec, 8)
    _check_clean(grasp_rec, "grasp")
    assert np.all(grasp_rec.dataset.group == 0)


@pytest.mark.slow
def test_pour_dataset_format_and_clean(pour_rec):
    _check_format(pour_rec, 15)
    _check_clean(pour_rec, "pour")
    ds = pour_rec.dataset
    groups = [int(ds.group[rows[0]]) for rows in ds.demo_slices()]
    assert groups == [0] * 5 + [1] * 5 + [2] * 5


@pytest.mark.slow
def test_grasp_demos_are_side_grasps_with_a_90_degree_turn(grasp_rec):
    ds = grasp_rec.dataset
    scene, spec = demo_parts(load_skill("grasp"))
    can = np.array(scene.object(spec.target).position)
    starts = np.array([ds.position[rows[0]] for rows in ds.demo_slices()])
    spread = np.max(np.linalg.norm(starts[:, None] - starts[None], axis=2))
    twists, finals = [], []
    for rows in ds.demo_slices():
        p, q = ds.position[rows], ds.orientation[rows]
        R = quat_to_matrix(q[-1])
        a = R[:, 2]  # the approach axis
        rel = quat_multiply(q[-1], quat_conjugate(q[0]))
        rel = rel if rel[0] >= 0 else -rel
        twist = math.degrees(2.0 * math.atan2(rel[1:] @ a, rel[0]))  # swing-twist about a
        twists.append(twist)
        finals.append(q[-1])
        assert 75.0 <= abs(twist) <= 105.0
        assert math.degrees(quat_angle(q[0], q[-1])) <= abs(twist) + 10.0  # mostly that twist
        # side grasp: approach axis and closing direction horizontal, hand x vertical
        assert abs(a[2]) < math.sin(math.radians(5)) and abs(R[2, 1]) < math.sin(math.radians(6))
        # the TCP ends beside the can on its axis, at grasp height
        assert np.linalg.norm(p[-1, :2] - can) < 0.01
        assert abs(p[-1, 2] - spec.grasp.height) < 0.005
        # the last 10 cm are a horizontal straight approach along the approach axis
        near = np.linalg.norm(p - p[-1], axis=1) < 0.10
        assert np.max(np.abs(p[near, 2] - p[-1, 2])) < 0.003
        lateral = np.cross(p[near] - p[-1], a)
        assert np.max(np.linalg.norm(lateral, axis=1)) < 0.01
    F = np.array(finals)
    pair = np.degrees(quat_angle(F[:, None], F[None]))
    print(
        f"\ngrasp: start spread {spread:.3f} m, twists {np.round(twists, 1)} deg, final "
        f"orientations within {pair.max():.1f} deg"
    )
    assert spread >= 0.30
    assert 1.0 <= pair.max() <= 10.0  # a few degrees apart, as in the paper


def _top_view_cross(A: np.ndarray, B: np.ndarray) -> bool:
    """Whether two polylines (N, 3) intersect when seen from above (z ignored)."""
    a0, a1 = A[:-1, None, :2], A[1:, None, :2]
    b0, b1 = B[None, :-1, :2], B[None, 1:, :2]
    d1, d2, r = a1 - a0, b1 - b0, b0 - a0

    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    den = cross(d1, d2)
    ok = np.abs(den) > 1e-15
    den = np.where(ok, den, 1.0)
    t, u = cross(r, d2) / den, cross(r, d1) / den
    return bool(np.any(ok & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)))


def test_top_view_crossing_helper():
    t = np.linspace(0, 1, 20)[:, None]
    A = np.hstack([t, t, 0 * t])  # the diagonal at z = 0
    B = np.hstack([t, 1 - t, 0 * t + 0.5])  # the other diagonal, 0.5 m higher
    C = np.hstack([t, t + 0.1, 0 * t])  # parallel to A
    assert _top_view_cross(A, B) and not _top_view_cross(A, C)


@pytest.mark.slow
def test_a_demo_that_hits_an_object_is_refused(robot_cfg, tmp_path):
    """The checks can fail: a can in the approach corridor is hit, so the grasp is not clean."""
    data = _skill_data("grasp")
    data["scene"]["objects"].append(
        {"name": "blocker", "kind": "can", "position": [0.5, -0.12], "radius": 0.033,
         "height": 0.16}
    )  # fmt: skip
    data["demos"].update(count=1, max_attempts=1)
    with pytest.raises(DemoRecordingError, match=r"not clean after 1 attempts: .*collisions"):
        record_skill_detailed(_skill(data), robot_cfg, progress=False)


@pytest.mark.slow
def test_pour_demos_reach_the_can_then_pour_into_the_cup(pour_rec):
    ds = pour_rec.dataset
    scene, spec = demo_parts(load_skill("pour"))
    carries: dict[int, list[np.ndarray]] = {0: [], 1: [], 2: []}
    tilts = []
    for rows in ds.demo_slices():
        g = int(ds.group[rows[0]])
        can = scene.object(spec.groups[g].can)
        cup = scene.object(spec.groups[g].cup)
        p, q = ds.position[rows], ds.orientation[rows]
        # reaches its can: the TCP on the can's axis at grasp height
        d_can = np.linalg.norm(p - [*can.position, spec.grasp.height], axis=1)
        k_g = int(np.argmin(d_can))
        assert d_can[k_g] < 0.01
        # the can's axis in the hand frame at the grasp, then in the world along the demo
        R = quat_to_matrix(q)
        R_g = R[k_g]
        up = np.einsum("nij,j->ni", R, R_g.T @ np.array([0.0, 0.0, 1.0]))
        tilt = np.degrees(np.arccos(np.clip(up[:, 2], -1.0, 1.0)))
        k_t = int(np.argmax(tilt))
        assert k_t > k_g and tilt[k_t] >= 90.0
        tilts.append(tilt[k_t])
        # upright while lifted and carried until the tilt begins
        lift_end = k_g + np.flatnonzero(p[k_g:, 2] > p[k_g, 2] + spec.lift.height - 0.01)[0]
        assert tilt[k_g : lift_end + 1].max() < 5.0
        # the mouth is over the cup at the full tilt, above its rim
        mouth0 = np.array([*can.position, OBJECT_LIFT + can.height])
        mouth = p[k_t] + R[k_t] @ (R_g.T @ (mouth0 - p[k_g]))
        assert np.linalg.norm(mouth[:2] - np.array(cup.position)) < cup.radius
        assert mouth[2] > OBJECT_LIFT + cup.height + 0.05
        # the tilt axis is horizontal: the can axis turned in a vertical plane
        axis = np.cross(up[k_g], up[k_t])
        assert abs(axis[2]) / np.linalg.norm(axis) < math.sin(math.radians(10))
        carries[g].append(p[k_g : k_t + 1])
    crossings = {}
    for a in range(3):
        for b in range(a + 1, 3):
            ok = 0
            for A in carries[a]:
                for B in carries[b]:
                    d3 = np.min(np.linalg.norm(A[::5, None] - B[None, ::5], axis=2))
                    ok += _top_view_cross(A[::5], B[::5]) or d3 < 0.03
            crossings[(a, b)] = ok
            assert ok == len(carries[a]) * len(carries[b]), (a, b, ok)
    print(f"\npour: max tilts {np.round(tilts, 1)} deg; carry paths crossing {crossings}")


# how far another CPU's rounding may move the recorded poses (m; per quaternion component)
ROUNDING = {"position": 5e-5, "orientation": 5e-4}


@pytest.mark.slow
def test_shipped_datasets_are_these_recordings(grasp_rec, pour_rec):
    """model/pretrained/{grasp,pour}.npz are the recordings checked above: the same rows, demos,
    groups and times, and poses equal up to rounding. (On the machine that recorded them, the
    same bytes. Another CPU, or a new release of a library, may round differently (BLAS kernels
    and numba's code are chosen for the CPU), and the pour's grasps of the can magnify that: on
    an AMD EPYC VM the grasp poses came out up to 6e-11 off, the pour positions 3.4e-6 m and
    its quaternions 4.4e-5. A stale dataset, recorded with other scripts or settings, differs
    by millimetres.)"""
    for name, rec in (("grasp", grasp_rec), ("pour", pour_rec)):
        shipped, now = load_dataset(PRETRAINED_DIR / f"{name}.npz"), rec.dataset
        for key in ("demo", "group", "time"):
            assert np.array_equal(getattr(now, key), getattr(shipped, key)), f"{name}.npz: {key}"
        off = {}
        for key in ROUNDING:
            a, b = getattr(now, key), getattr(shipped, key)
            assert a.shape == b.shape, f"{name}.npz is stale: {key} {b.shape}, recorded {a.shape}"
            off[key] = float(np.max(np.abs(a - b)))
        print(f"\n{name}.npz against this recording: position {off['position']:.2g} m, "
              f"orientation {off['orientation']:.2g}")  # fmt: skip
        for key, bound in ROUNDING.items():
            assert off[key] <= bound, f"{name}.npz is stale: {key} {off[key]:.3g} off"


@pytest.mark.slow
def test_same_seed_same_bytes(tmp_path):
    """A one-demo pour through the CLI, twice with one seed and once with another: on one
    machine, the same seed gives the same bytes. (That a whole skill recorded again gives the
    shipped files, up to another machine's rounding: test_shipped_datasets_are_these_recordings.)"""
    data = _skill_data("pour")
    data["name"] = "pour_one"
    data["demos"]["groups"] = data["demos"]["groups"][2:]
    data["demos"]["count"] = 1
    skill = tmp_path / "pour_one.yaml"
    skill.write_text(yaml.safe_dump(data))
    outs = [tmp_path / "p0.npz", tmp_path / "p1.npz", tmp_path / "p2.npz"]
    for out, seed in zip(outs, ("0", "0", "1"), strict=True):
        assert (
            demos_main(["--skill", str(skill), "--seed", seed, "--out", str(out), "--quiet"]) == 0
        )
    assert outs[0].read_bytes() == outs[1].read_bytes()
    a, c = load_dataset(outs[0]), load_dataset(outs[2])
    assert a.n_demos == 1 and not np.array_equal(a.position[:10], c.position[:10])
