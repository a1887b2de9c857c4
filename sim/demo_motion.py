"""Human-like scripted TCP motions for the robot demonstrations, with per-demo random variation.

Positions follow minimum-jerk curves: through task via-points a quintic interpolating spline
(C4 at the via-points, the minimiser of the integrated squared jerk for the given passing times),
with given velocity and zero acceleration at its ends, so consecutive pieces (reach, then a
straight approach; a straight lift, then the carry) join with continuous velocity and
acceleration. Orientations go from key to key along the slerp geodesic with the minimum-jerk
profile 10u^3 - 15u^4 + 6u^5 in the slerp parameter (at rest at every key).

Each demo draws its variation from `numpy.random.Generator(SeedSequence([seed, seed_offset,
group, index, attempt]))`: start pose, via-points, durations, timing limits, final orientation.
The controller re-times every path on its arc length (Ruckig within the demo's `TimingLimits`),
so the script's durations shape the geometry (via-point passing, when the hand turns relative to
where it is) and the speed and acceleration limits set the recorded timing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline, make_interp_spline
from scipy.spatial.transform import Rotation

from controller.quaternion import matrix_to_quat, quat_make_continuous, quat_slerp
from controller.robot_config import TimingLimits
from sim.demo_config import (
    DemoSpec,
    GraspDemos,
    PourDemos,
    ReachSpec,
    SceneObject,
    SceneSpec,
    Vec3,
    ViaPoint,
)
from sim.panda_scene import OBJECT_LIFT, TABLE_TOP_Z

Array = NDArray[np.float64]

SCRIPT_RATE = 1000.0  # Hz: the script is evaluated this densely before resampling
PATH_SPACING = 0.004  # scaled arc length between the samples handed to PosePath.from_samples
_Z = np.array([0.0, 0.0, 1.0])


def min_jerk(u: Array) -> Array:
    """Minimum-jerk profile on [0, 1] (clamped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)


# ----------------------------------------------------------------------------- positions
def quintic_through(
    times: Array, points: Array, v_start: Array | None = None, v_end: Array | None = None
) -> BSpline:
    """Quintic spline through `points` (K, 3) at `times`: end velocities given, accelerations 0."""
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    if len(times) != len(points) or len(times) < 2 or np.any(np.diff(times) <= 0):
        raise ValueError("need >= 2 points at strictly increasing times")
    v0 = np.zeros(3) if v_start is None else np.asarray(v_start, dtype=float)
    v1 = np.zeros(3) if v_end is None else np.asarray(v_end, dtype=float)
    zero = np.zeros(3)
    return make_interp_spline(
        times, points, k=5, bc_type=([(1, v0), (2, zero)], [(1, v1), (2, zero)])
    )


@dataclass(frozen=True)
class PositionTrack:
    """Consecutive quintic splines in time (each starts where the previous ends)."""

    starts: tuple[float, ...]  # start time of each piece
    pieces: tuple[BSpline, ...]

    @staticmethod
    def chain(pieces: list[BSpline]) -> PositionTrack:
        starts, t = [], 0.0
        for p in pieces:
            starts.append(t)
            t += float(p.t[-1] - p.t[0])
        return PositionTrack(tuple(starts), tuple(pieces))

    @property
    def duration(self) -> float:
        p = self.pieces[-1]
        return self.starts[-1] + float(p.t[-1] - p.t[0])

    def __call__(self, t: Array) -> Array:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        out = np.empty((len(t), 3))
        idx = np.searchsorted(np.asarray(self.starts), t, side="right") - 1
        for k, piece in enumerate(self.pieces):
            m = idx == k
            if np.any(m):
                out[m] = piece(piece.t[0] + t[m] - self.starts[k])
        return out


# ----------------------------------------------------------------------------- orientations
@dataclass(frozen=True)
class OrientationKeys:
    """Orientation keys (w,x,y,z) at increasing times; minimum-jerk slerp between neighbours."""

    times: Array  # (K,)
    quats: Array  # (K, 4), sign-continuous

    @staticmethod
    def from_matrices(times: list[float], rotations: list[Array]) -> OrientationKeys:
        t = np.asarray(times, dtype=float)
        keep = np.concatenate([[True], np.diff(t) > 1e-9])  # a key at a repeated time is dropped
        q = matrix_to_quat(np.asarray(rotations)[keep])
        return OrientationKeys(t[keep], quat_make_continuous(q))

    def __call__(self, t: Array) -> Array:
        t = np.asarray(t, dtype=float)
        out = np.empty((len(t), 4))
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 1)
        out[:] = self.quats[k]
        for i in range(len(self.times) - 1):
            m = (k == i) & (t > self.times[i])
            if np.any(m):
                u = min_jerk((t[m] - self.times[i]) / (self.times[i + 1] - self.times[i]))
                out[m] = quat_slerp(self.quats[i], self.quats[i + 1], u)
        return out


@dataclass(frozen=True)
class ScriptedMotion:
    """A scripted TCP motion: positions and orientations over [0, duration]."""

    position: PositionTrack
    orientation: OrientationKeys

    @property
    def duration(self) -> float:
        return self.position.duration

    def sample(self, t: Array) -> tuple[Array, Array]:
        return self.position(t), self.orientation(t)

    def path_samples(self, rho: float, spacing: float = PATH_SPACING) -> tuple[Array, Array]:
        """Poses evenly spaced in scaled arc length (rho m/rad) for `PosePath.from_samples`."""
        n = max(2, math.ceil(self.duration * SCRIPT_RATE) + 1)
        t = np.linspace(0.0, self.duration, n)
        p, q = self.sample(t)
        dth = 2.0 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=1)), 0.0, 1.0))
        ds = np.sqrt(np.sum(np.diff(p, axis=0) ** 2, axis=1) + (rho * dth) ** 2)
        s = np.concatenate([[0.0], np.cumsum(ds)])
        m = max(2, math.ceil(s[-1] / spacing) + 1)
        t_even = np.interp(np.linspace(0.0, s[-1], m), s, t)
        return self.sample(t_even)


# ----------------------------------------------------------------------------- frames
def side_rotation(yaw: float, pitch: float = 0.0, twist: float = 0.0) -> Array:
    """Hand frame for a side grasp: z (approach) at world `yaw`, tilted down by `pitch`; x down.

    The closing direction (hand y) is horizontal; `twist` then turns the hand about its z axis.
    """
    a = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch)]
    )
    x = -_Z + a * a[2]  # the world's down, orthogonal to the approach axis
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(a, x), a])
    return rotation_about(a, twist) @ R


def rotation_about(axis: Array, angle: float) -> Array:
    axis = np.asarray(axis, dtype=float)
    return Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()


def random_rotation(rng: np.random.Generator, max_deg: float) -> Array:
    """A rotation about a uniformly random axis by an angle uniform in [0, max_deg]."""
    axis = rng.normal(size=3)
    angle = math.radians(max_deg) * rng.uniform()
    return rotation_about(axis, angle)


def bearing(obj: SceneObject) -> float:
    return math.atan2(obj.position[1], obj.position[0])


def horizontal(v: Array) -> Array:
    h = np.array([v[0], v[1], 0.0])
    return h / np.linalg.norm(h)


# ----------------------------------------------------------------------------- plans
@dataclass(frozen=True)
class Phase:
    """One path for the controller, then `dwell` seconds at rest; then `grasp` is attached."""

    motion: ScriptedMotion
    dwell: float
    grasp: str | None = None


@dataclass(frozen=True)
class DemoPlan:
    """Everything one demo needs, drawn from the seed; poses as [x, y, z, qw, qx, qy, qz]."""

    group: int
    index: int  # within the group
    attempt: int
    timing: TimingLimits
    phases: tuple[Phase, ...]
    start_pose: Array
    grasp_pose: Array
    target: str  # the can
    cup: str | None = None
    pour_pose: Array | None = None


def demo_rng(
    seed: int, seed_offset: int, group: int, index: int, attempt: int
) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, seed_offset, group, index, attempt]))


class _Draw:
    """The draws of one demo, in a fixed order."""

    def __init__(self, rng: np.random.Generator, duration_jitter: float) -> None:
        self.rng = rng
        self.dj = duration_jitter

    def factor(self, jitter: float) -> float:
        return 1.0 + float(self.rng.uniform(-jitter, jitter))

    def duration(self, nominal: float) -> float:
        return nominal * self.factor(self.dj)

    def vec(self, half_width: float) -> Array:
        return self.rng.uniform(-half_width, half_width, size=3)

    def angle(self, half_width_deg: float) -> float:
        return math.radians(float(self.rng.uniform(-half_width_deg, half_width_deg)))


def _pose(p: Array, R: Array) -> Array:
    return np.concatenate([p, matrix_to_quat(R)])


def _via_points(
    d: _Draw, a: Array, b: Array, vias: tuple[ViaPoint, ...]
) -> list[tuple[float, Array]]:
    return [(v.at, a + v.at * (b - a) + np.array(v.offset) + d.vec(v.jitter)) for v in vias]


def demo_timing(spec: DemoSpec, robot: TimingLimits, d: _Draw) -> TimingLimits:
    """The demo's Cartesian limits (angular = linear / rho of robot.yaml)."""
    rho = robot.max_linear_velocity / robot.max_angular_velocity
    v = spec.timing.speed * d.factor(spec.timing.jitter)
    a = spec.timing.acceleration * d.factor(spec.timing.jitter)
    return TimingLimits(
        max_linear_velocity=v,
        max_angular_velocity=v / rho,
        max_linear_acceleration=a,
        max_angular_acceleration=a / rho,
        max_jerk=spec.timing.jerk,
    )


def _reach_and_grasp(
    spec: DemoSpec, can: SceneObject, d: _Draw, start_no: int, centre: Vec3 | None = None
) -> tuple[Array, Array, Array, Array, ScriptedMotion]:
    """Start pose (near `centre`, else the shared start centre `start_no`), grasp pose and the
    reach + straight approach motion."""
    st, g = spec.start, spec.grasp
    # the grasp: TCP on the can's axis at grasp height, approach axis horizontal-ish
    yaw = bearing(can) + math.radians(g.yaw_from_bearing_deg) + d.angle(g.yaw_jitter_deg)
    roll = math.radians(g.twist_deg) + d.angle(g.roll_jitter_deg)
    R_g = side_rotation(yaw, d.angle(g.pitch_jitter_deg), roll)
    p_g = np.array([*can.position, TABLE_TOP_Z + g.height]) + d.vec(g.position_jitter)
    a = horizontal(R_g[:, 2])
    p_pre = p_g - g.standoff * a
    # the start
    c = np.array(st.centres[start_no % len(st.centres)] if centre is None else centre)
    p_s = c + d.vec(st.position_jitter)
    R_s = random_rotation(d.rng, st.orientation_jitter_deg) @ side_rotation(
        math.radians(st.yaw_deg), 0.0, math.radians(st.twist_deg)
    )
    T_r = d.duration(spec.reach.duration)
    T_a = d.duration(g.approach_duration)
    motion = _reach_motion(spec.reach, d, p_s, R_s, p_pre, p_g, R_g, a, T_r, T_a, g.entry_speed)
    return p_s, R_s, p_g, R_g, motion


def _reach_motion(
    reach: ReachSpec,
    d: _Draw,
    p_s: Array,
    R_s: Array,
    p_pre: Array,
    p_g: Array,
    R_g: Array,
    a: Array,
    T_r: float,
    T_a: float,
    entry: float,
) -> ScriptedMotion:
    vias = _via_points(d, p_s, p_pre, reach.via)
    v_entry = a * entry * float(np.linalg.norm(p_g - p_pre)) / T_a
    times = [0.0, *(f * T_r for f, _ in vias), T_r]
    pts = [p_s, *(p for _, p in vias), p_pre]
    track = PositionTrack.chain(
        [
            quintic_through(np.array(times), np.array(pts), None, v_entry),
            quintic_through(np.array([0.0, T_a]), np.array([p_pre, p_g]), v_entry, None),
        ]
    )
    r0, r1 = reach.rotate
    keys = OrientationKeys.from_matrices([0.0, r0 * T_r, r1 * T_r, T_r + T_a], [R_s, R_s, R_g, R_g])
    return ScriptedMotion(track, keys)


def plan_demo(
    scene: SceneSpec,
    spec: DemoSpec,
    robot_timing: TimingLimits,
    seed: int,
    group: int,
    index: int,
    attempt: int = 0,
) -> DemoPlan:
    """Draw demo `index` of `group` (attempt `attempt`) and script its phases."""
    d = _Draw(demo_rng(seed, spec.seed_offset, group, index, attempt), spec.duration_jitter)
    timing = demo_timing(spec, robot_timing, d)
    start_no = group * spec.count + index
    if isinstance(spec, GraspDemos):
        can = scene.object(spec.target)
        p_s, R_s, p_g, R_g, reach = _reach_and_grasp(spec, can, d, start_no)
        return DemoPlan(
            group, index, attempt, timing, (Phase(reach, spec.grasp.dwell),),
            _pose(p_s, R_s), _pose(p_g, R_g), can.name,
        )  # fmt: skip
    assert isinstance(spec, PourDemos)
    grp = spec.groups[group]
    can, cup = scene.object(grp.can), scene.object(grp.cup)
    p_s, R_s, p_g, R_g, reach = _reach_and_grasp(spec, can, d, start_no, grp.start)
    carry, p_p, R_p = _pour_motion(spec, can, cup, d, p_g, R_g)
    return DemoPlan(
        group,
        index,
        attempt,
        timing,
        (Phase(reach, spec.grasp.dwell, grasp=can.name), Phase(carry, spec.pour.dwell)),
        _pose(p_s, R_s),
        _pose(p_g, R_g),
        can.name,
        cup.name,
        _pose(p_p, R_p),
    )


def _pour_motion(
    spec: PourDemos, can: SceneObject, cup: SceneObject, d: _Draw, p_g: Array, R_g: Array
) -> tuple[ScriptedMotion, Array, Array]:
    """Lift straight up, carry (hand yawing, can upright), tilt the mouth over the cup."""
    lift, carry, pour = spec.lift, spec.carry, spec.pour
    T_l = d.duration(lift.duration)
    T_c = d.duration(carry.duration)
    # the pour orientation: the grasp orientation yawed (the can stays upright), then tilted
    yaw_g = math.atan2(R_g[1, 2], R_g[0, 2])
    yaw_p = bearing(cup) + math.radians(pour.yaw_from_bearing_deg) + d.angle(pour.yaw_jitter_deg)
    R_c = rotation_about(_Z, yaw_p - yaw_g) @ R_g
    tilt = math.radians(pour.tilt_deg) + d.angle(pour.tilt_jitter_deg)
    sign = 1.0 if pour.tilt_side == "right" else -1.0
    R_p = rotation_about(horizontal(R_c[:, 2]), sign * tilt) @ R_c
    # the can's mouth, in the hand frame of the (scripted) grasp
    mouth = np.array([*can.position, TABLE_TOP_Z + OBJECT_LIFT + can.height])
    mouth_in_hand = R_g.T @ (mouth - p_g)
    target = np.array([*cup.position, TABLE_TOP_Z + OBJECT_LIFT + cup.height + pour.mouth_height])
    p_p = target + d.vec(pour.position_jitter) - R_p @ mouth_in_hand
    # positions: straight lift, then the carry spline
    p_l = p_g + lift.height * _Z
    v_exit = _Z * lift.exit_speed * lift.height / T_l
    vias = _via_points(d, p_l, p_p, carry.via)
    times = [0.0, *(f * T_c for f, _ in vias), T_c]
    pts = [p_l, *(p for _, p in vias), p_p]
    track = PositionTrack.chain(
        [
            quintic_through(np.array([0.0, T_l]), np.array([p_g, p_l]), None, v_exit),
            quintic_through(np.array(times), np.array(pts), v_exit, None),
        ]
    )
    r0, r1 = carry.rotate
    keys = OrientationKeys.from_matrices(
        [0.0, T_l + r0 * T_c, T_l + r1 * T_c, T_l + carry.tilt_from * T_c, T_l + T_c],
        [R_g, R_g, R_c, R_c, R_p],
    )
    return ScriptedMotion(track, keys), p_p, R_p
