"""Record robot demonstrations: scripted human-like motions executed in MuJoCo by our controller.

For each demo: IK to the start pose, a short settle, then each scripted phase is handed to the
`CartesianController` as one dense `PosePath.from_samples` and run closed-loop at 1 kHz, lock-step
with MuJoCo. The recorded pose is the simulated robot's TCP (`MujocoPanda.tcp_pose()`) at 100 Hz,
not the script. A grasped can is attached at its current pose relative to the hand and carried
kinematically (its mocap pose follows the hand). Every demo is checked: contacts of the arm with
the table or any object not held, penetration of the held can into the table or another object,
joint position/velocity/torque beyond robot.yaml (`app.run_summary.limit_violations`), and that each
phase ends at its scripted pose. A demo that is not clean is drawn again (next `attempt` of the
seed sequence, at most `demos.max_attempts` times); then `DemoRecordingError` is raised.
"""

from __future__ import annotations

import gc
import itertools
import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco
import numpy as np
from tqdm import tqdm

from app.clocks import LockstepClock
from app.control_loop import ControlLoop
from app.obstacle_sources import NoObstacles
from app.run_summary import limit_violations
from controller.controller import CartesianController, StepInfo
from controller.ik import IKError, solve_ik
from controller.pose_path import PosePath
from controller.quaternion import quat_angle, quat_to_matrix
from controller.robot_config import RobotConfig
from controller.robot_model import RobotModel, arm_links, build_robot_model
from geometry.spheres import Spheres
from model.config_io import ConfigError
from model.dataset import DemoDataset
from model.skill_config import SkillConfig
from sim.demo_config import DemoSpec, GraspDemos, SceneSpec, demo_parts, skill_source
from sim.demo_motion import DemoPlan, plan_demo
from sim.mujoco_robot import MujocoPanda
from sim.panda_scene import PandaScene, build_scene

RECORD_EVERY = 10  # control steps between recorded rows: 100 Hz at 1 kHz
IK_MARGIN = 0.15  # rad: start configurations keep this far from the joint limits
REST_JOINT_SPEED = 0.02  # rad/s: the arm is at rest when every joint is slower
REST_WAIT = 2.0  # s: longest wait for rest after a phase's dwell
END_POSITION_TOL = 0.01  # m: the TCP must end each phase this close to the scripted pose
END_ANGLE_TOL = 3.0  # degrees
MIN_CLEARANCE = 0.005  # m: arm to table/other objects and held can to table/objects, at least
CLEARANCE_CAP = 0.1  # m: distances are measured up to this
SETTLE_STEP = 1e-4  # m: the settle path moves the command this little (a path needs a length)


class DemoRecordingError(RuntimeError):
    """A demo stayed unclean after every allowed attempt; the message says why."""


@dataclass
class DemoReport:
    """Figures of one recorded demo (clearances in m, capped at 0.1)."""

    demo: int
    group: int
    index: int
    attempt: int
    rows: int
    duration_s: float
    speed_limit: float  # m/s, this demo's TCP speed limit
    collisions: int  # arm-table/object contacts begun (objects not held) + held-can penetrations
    contact_steps: int
    limit_violations: dict[str, int]
    min_joint_margin: float  # rad to the URDF limits
    max_velocity_ratio: float  # max |dq| / limit
    max_torque_ratio: float  # max |tau| / limit
    min_table_clearance: float  # arm (base excluded) to the table
    min_object_clearance: float  # arm to every object but the demo's can
    min_target_clearance: float  # arm to the demo's can before it is grasped (for information)
    min_held_clearance: float | None  # held can to the other objects (to the table: no penetration)
    tracking_rms_m: float  # commanded vs measured TCP
    tracking_max_m: float
    end_position_error_m: float  # worst over the phases
    end_angle_error_deg: float
    qp_fallbacks: int
    numerical_faults: int
    timing_errors: int
    problems: list[str] = field(default_factory=list)

    @property
    def clean(self) -> bool:
        return not self.problems


@dataclass
class Recording:
    dataset: DemoDataset
    reports: list[DemoReport]
    redraws: int  # demos drawn again because an attempt was not clean
    wall_time_s: float

    def worst(self) -> dict[str, Any]:
        r = self.reports
        held = [x.min_held_clearance for x in r if x.min_held_clearance is not None]
        return {
            "collisions": max(x.collisions for x in r),
            "limit_violations": max(sum(x.limit_violations.values()) for x in r),
            "min_table_clearance_m": min(x.min_table_clearance for x in r),
            "min_object_clearance_m": min(x.min_object_clearance for x in r),
            "min_held_clearance_m": min(held) if held else None,
            "min_joint_margin_rad": min(x.min_joint_margin for x in r),
            "max_velocity_ratio": max(x.max_velocity_ratio for x in r),
            "max_torque_ratio": max(x.max_torque_ratio for x in r),
            "tracking_max_m": max(x.tracking_max_m for x in r),
            "end_position_error_m": max(x.end_position_error_m for x in r),
            "qp_fallbacks": sum(x.qp_fallbacks for x in r),
            "redraws": self.redraws,
        }


@dataclass
class _Context:
    cfg: RobotConfig
    panda: RobotModel
    scene: PandaScene
    spec_scene: SceneSpec
    spec: DemoSpec


def check_timing(spec: DemoSpec, cfg: RobotConfig, source: str) -> None:
    """The demos' timing limits (with jitter) must stay within robot.yaml's."""
    t, lim = spec.timing, cfg.timing
    top = 1.0 + t.jitter
    for key, value, limit in (
        ("speed", t.speed * top, lim.max_linear_velocity),
        ("acceleration", t.acceleration * top, lim.max_linear_acceleration),
        ("jerk", t.jerk, lim.max_jerk),
    ):
        if value > limit + 1e-12:
            raise ConfigError(
                f"{source}: demos.timing.{key}: {value:.4g} (with jitter) exceeds the robot's "
                f"timing limit {limit:.4g} in robot.yaml"
            )
    lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
    seed = np.array(spec.ik_seed)
    if np.any(seed < lo) or np.any(seed > hi):
        raise ConfigError(f"{source}: demos.ik_seed: outside the joint limits of robot.yaml")


def demo_count(spec: DemoSpec) -> tuple[int, int]:
    """(groups, demos per group)."""
    return (1 if isinstance(spec, GraspDemos) else len(spec.groups)), spec.count


def record_skill_detailed(
    skill: SkillConfig, robot_cfg: RobotConfig, seed: int = 0, progress: bool = True
) -> Recording:
    """Record every demo of a robot skill; raises DemoRecordingError if one stays unclean."""
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer (got {seed})")
    source = skill_source(skill)
    scene_spec, spec = demo_parts(skill, source)
    check_timing(spec, robot_cfg, source)
    ctx = _Context(
        robot_cfg,
        build_robot_model(robot_cfg),
        build_scene(robot_cfg, objects=scene_spec.objects),
        scene_spec,
        spec,
    )
    n_groups, per_group = demo_count(spec)
    wall0 = time.perf_counter()
    rows: list[tuple[np.ndarray, np.ndarray, int, int]] = []
    reports: list[DemoReport] = []
    redraws = 0
    bar = tqdm(total=n_groups * per_group, unit="demo", desc=skill.name, disable=not progress)
    try:
        for group in range(n_groups):
            for index in range(per_group):
                demo_no = group * per_group + index
                failures = []
                for attempt in range(spec.max_attempts):
                    plan = plan_demo(
                        scene_spec, spec, robot_cfg.timing, seed, group, index, attempt
                    )
                    pos, quat, report = record_demo(ctx, plan, demo_no)
                    if report.clean:
                        break
                    failures.append(f"attempt {attempt}: {'; '.join(report.problems)}")
                    redraws += 1
                else:
                    raise DemoRecordingError(
                        f"{source}: demo {demo_no} (group {group}, #{index}) is not clean after "
                        f"{spec.max_attempts} attempts: " + " | ".join(failures)
                    )
                rows.append((pos, quat, demo_no, group))
                reports.append(report)
                bar.set_postfix(attempt=attempt, rows=report.rows, refresh=False)
                bar.update(1)
    finally:
        bar.close()
    dataset = DemoDataset(
        position=np.concatenate([r[0] for r in rows]),
        orientation=np.concatenate([r[1] for r in rows]),
        demo=np.concatenate([np.full(len(r[0]), r[2], dtype=np.int64) for r in rows]),
        time=np.concatenate([np.arange(len(r[0])) * (RECORD_EVERY * robot_cfg.control_period)
                             for r in rows]),
        group=np.concatenate([np.full(len(r[0]), r[3], dtype=np.int64) for r in rows]),
    ).validate(source)  # fmt: skip
    return Recording(dataset, reports, redraws, time.perf_counter() - wall0)


def record_skill(
    skill_cfg: SkillConfig, robot_cfg: RobotConfig, seed: int = 0, progress: bool = True
) -> DemoDataset:
    """The demonstration dataset of a robot skill (`grasp`, `pour`): same seed, same arrays."""
    return record_skill_detailed(skill_cfg, robot_cfg, seed, progress).dataset


# ----------------------------------------------------------------------------- one demo
class _Monitor:
    """The demo's world, as an observer of the control loop (app.control_loop.Observer): the
    held can carried with the hand, the physics stepped, and per-step bookkeeping: the recorded
    TCP poses, contacts, clearances, joint logs."""

    def __init__(self, ctx: _Context, robot: MujocoPanda, target: int) -> None:
        s = ctx.scene
        self.robot = robot
        self.target = target  # object index of the demo's can
        self.world = np.concatenate([[s.table_geom_id], s.object_geom_ids]).astype(int)
        base = s.link_body_ids[arm_links(ctx.cfg)[0]]
        self.arm = [int(g) for g in s.robot_geom_ids if s.model.geom_bodyid[g] != base]
        self.held: int | None = None
        self.others: list[int] = []  # geoms of the objects not held
        self.rel_pos = np.zeros(3)
        self.rel_rot = np.eye(3)
        self.contacts_now: set[tuple[int, int]] = set()
        self.pairs: set[tuple[int, int]] = set()  # every (robot geom, other geom) that touched
        self.held_inside = False
        self.held_hits = 0
        self.collisions = 0
        self.contact_steps = 0
        self.table = self.objects = self.target_min = CLEARANCE_CAP
        self.held_min: float | None = None
        self.q: list[np.ndarray] = []
        self.dq: list[np.ndarray] = []
        self.tau: list[np.ndarray] = []
        self.track: list[float] = []
        self.recording = False  # the TCP poses recorded (after the settling at the start)
        self.k = 0  # control steps recorded
        self.positions: list[np.ndarray] = []
        self.quats: list[np.ndarray] = []

    def see(self, i: int, t: float, obstacles: Spheres) -> None:
        """Before the step: every RECORD_EVERY steps the TCP pose recorded (and the arm's
        clearances sampled); the held can moved with the hand."""
        self.robot.forward_kinematics()
        if self.recording:
            if self.k % RECORD_EVERY == 0:
                p = self.robot.tcp_pose()
                self.positions.append(p[:3])
                self.quats.append(p[3:])
                self.sample_clearance()
            self.k += 1
        self.carry()

    def stepped(self, i: int, q: np.ndarray, dq: np.ndarray, info: StepInfo) -> None:
        """After the torque is written: the physics step, its contacts, the joint logs."""
        self.robot.step()
        self.after_step()
        self.q.append(q)
        self.dq.append(dq)
        self.tau.append(info.tau)
        self.track.append(float(np.linalg.norm(info.command_position - info.tcp_position)))

    def attach(self, k: int) -> None:
        """Hold object k at its current pose relative to the TCP."""
        r = self.robot
        r.forward_kinematics()
        p_t, R_t = r.data.site_xpos[r.scene.tcp_site_id], r.data.site_xmat[r.scene.tcp_site_id]
        R_t = R_t.reshape(3, 3)
        p_o, q_o = np.split(r.object_pose(k), [3])
        self.rel_pos = R_t.T @ (p_o - p_t)
        self.rel_rot = R_t.T @ quat_to_matrix(q_o)
        r.set_object_held(k, True)
        self.held = k
        self.held_min = CLEARANCE_CAP
        held_geom = r.scene.object_geom_ids[k]
        self.others = [int(g) for g in r.scene.object_geom_ids if g != held_geom]

    def carry(self) -> None:
        """Move the held object with the hand (poses of the current state must be up to date)."""
        if self.held is None:
            return
        r = self.robot
        sid = r.scene.tcp_site_id
        R_t = r.data.site_xmat[sid].reshape(3, 3)
        p = r.data.site_xpos[sid] + R_t @ self.rel_pos
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, (R_t @ self.rel_rot).ravel())
        r.set_object_pose(self.held, p, quat)

    def after_step(self) -> None:
        """Contacts of the step just taken (MuJoCo's, and the held can's distances)."""
        r = self.robot
        now = r.robot_world_contacts(self.world)
        new = now - self.contacts_now
        self.collisions += len(new)
        self.pairs.update(new)
        self.contact_steps += bool(now)
        self.contacts_now = now
        if self.held is not None:
            g = int(r.scene.object_geom_ids[self.held])
            # it was standing on the table: only a penetration counts there; to the other
            # objects, the clearance is kept as well
            d_table = r.geom_distance(g, int(r.scene.table_geom_id), CLEARANCE_CAP)
            d = min(
                (r.geom_distance(g, w, CLEARANCE_CAP) for w in self.others), default=CLEARANCE_CAP
            )
            self.held_min = d if self.held_min is None else min(self.held_min, d)
            inside = min(d, d_table) < 0.0
            hit = inside and not self.held_inside
            self.collisions += hit
            self.held_hits += hit
            self.held_inside = inside

    def sample_clearance(self) -> None:
        """Arm-to-world distances (100 Hz is enough: they change by < 3 mm between samples)."""
        r = self.robot
        s = r.scene
        table = int(s.table_geom_id)
        for g in self.arm:
            self.table = min(self.table, r.geom_distance(g, table, CLEARANCE_CAP))
            for k, og in enumerate(s.object_geom_ids):
                if k == self.held:
                    continue
                d = r.geom_distance(g, int(og), CLEARANCE_CAP)
                if k == self.target:
                    self.target_min = min(self.target_min, d)
                else:
                    self.objects = min(self.objects, d)


def record_demo(
    ctx: _Context, plan: DemoPlan, demo_no: int, log_out: dict[str, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray, DemoReport]:
    """Run one planned demo; returns the recorded positions (N,3), quaternions (N,4), report.

    `log_out`, if given, receives the 1 kHz joint log (q, dq, tau) and the tracking error.
    """
    cfg = ctx.cfg.model_copy(update={"timing": plan.timing})
    panda = ctx.panda
    robot = MujocoPanda(ctx.scene)
    target = ctx.scene.object_index(plan.target)
    mon = _Monitor(ctx, robot, target)
    problems: list[str] = []
    end_pos_err = end_ang_err = 0.0
    rho = plan.timing.max_linear_velocity / plan.timing.max_angular_velocity
    lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
    try:
        q0 = solve_ik(
            panda,
            plan.start_pose[:3],
            quat_to_matrix(plan.start_pose[3:]),
            np.array(ctx.spec.ik_seed),
            lo + IK_MARGIN,
            hi - IK_MARGIN,
        )
    except IKError as exc:
        return np.zeros((0, 3)), np.zeros((0, 4)), _failed_report(plan, demo_no, f"start IK: {exc}")
    robot.set_joint_state(q0)
    ctrl = CartesianController(cfg, panda, 0.0, distance_constraints=False)
    dt = cfg.control_period
    loop = ControlLoop(LockstepClock(dt), robot, ctrl, NoObstacles(), dt, observers=(mon,))
    cycles = itertools.count()

    def step() -> bool:
        """One 1 kHz cycle; returns whether the controller's path is done."""
        return loop.cycle(next(cycles)).path_done

    gc_was_enabled = gc.isenabled()
    gc.disable()  # a long lock-step loop must not be paused by the collector; re-enabled below
    try:
        # settle at the start pose (not recorded)
        start = plan.start_pose
        nudge = start.copy()
        nudge[2] += SETTLE_STEP
        ctrl.set_path(PosePath.from_waypoints(np.array([start, nudge]), plan.timing))
        for _ in range(round(ctx.spec.settle_time / dt)):
            step()
        mon.recording = True
        for n, phase in enumerate(plan.phases):
            p, q = phase.motion.path_samples(rho)
            path = PosePath.from_samples(p, q, plan.timing)
            ctrl.set_path(path)
            limit = path.length / plan.timing.max_linear_velocity * 3.0 + 5.0
            t = 0.0
            t_done: float | None = None
            while True:
                done = step()
                t += dt
                if done and t_done is None:
                    t_done = t
                if t_done is not None and t - t_done >= phase.dwell:
                    _, dq = robot.read_joint_state()
                    if np.max(np.abs(dq)) < REST_JOINT_SPEED:
                        break
                    if t - t_done >= phase.dwell + REST_WAIT:
                        problems.append(f"phase {n}: the arm did not come to rest")
                        break
                if t > limit:
                    problems.append(f"phase {n}: the path did not finish in {limit:.1f} s")
                    break
            robot.forward_kinematics()
            p_t, q_t = np.split(robot.tcp_pose(), [3])
            end = path.end_pose
            e_p = float(np.linalg.norm(p_t - end[:3]))
            e_a = math.degrees(float(quat_angle(q_t, end[3:])))
            end_pos_err, end_ang_err = max(end_pos_err, e_p), max(end_ang_err, e_a)
            if e_p > END_POSITION_TOL or e_a > END_ANGLE_TOL:
                problems.append(
                    f"phase {n}: ended {e_p * 1e3:.1f} mm, {e_a:.1f} deg off the script"
                )
            if phase.grasp is not None:
                mon.attach(ctx.scene.object_index(phase.grasp))
    finally:
        if gc_was_enabled:
            gc.enable()
        for k in range(len(ctx.scene.object_names)):
            robot.set_object_held(k, False)  # the model is shared by the next demo

    log = {"q": np.array(mon.q), "dq": np.array(mon.dq), "tau": np.array(mon.tau)}
    if log_out is not None:
        log_out.update(log, track=np.array(mon.track))
    viol = limit_violations(cfg, log)
    margin = float(np.min(np.minimum(log["q"] - lo, hi - log["q"])))
    vel = float(np.max(np.abs(log["dq"]) / np.array(cfg.velocity_limit)))
    trq = float(np.max(np.abs(log["tau"]) / np.array(cfg.torque_limit)))
    finite = bool(np.all(np.isfinite(log["q"])) and np.all(np.isfinite(log["tau"])))
    track = np.array(mon.track)
    c = ctrl.counters
    if mon.collisions:
        m = ctx.scene.model
        names = sorted({f"{m.geom(a).name}-{m.geom(b).name}" for a, b in mon.pairs})
        held = " and held-can penetration" if mon.held_inside or mon.held_hits else ""
        problems.append(f"{mon.collisions} collisions ({', '.join(names)}{held})")
    if sum(viol.values()):
        problems.append(f"limit violations {viol}")
    if not finite or c.numerical_faults:
        problems.append("non-finite state or torque")
    for name, value in (
        ("table", mon.table),
        ("other objects", mon.objects),
        ("held can", mon.held_min if mon.held_min is not None else CLEARANCE_CAP),
    ):
        if value < MIN_CLEARANCE:
            problems.append(f"clearance to {name} {value * 1e3:.1f} mm < {MIN_CLEARANCE * 1e3} mm")
    report = DemoReport(
        demo=demo_no,
        group=plan.group,
        index=plan.index,
        attempt=plan.attempt,
        rows=len(mon.positions),
        duration_s=len(mon.positions) * RECORD_EVERY * dt,
        speed_limit=plan.timing.max_linear_velocity,
        collisions=mon.collisions,
        contact_steps=mon.contact_steps,
        limit_violations=viol,
        min_joint_margin=margin,
        max_velocity_ratio=vel,
        max_torque_ratio=trq,
        min_table_clearance=float(mon.table),
        min_object_clearance=float(mon.objects),
        min_target_clearance=float(mon.target_min),
        min_held_clearance=None if mon.held_min is None else float(mon.held_min),
        tracking_rms_m=float(np.sqrt(np.mean(track**2))),
        tracking_max_m=float(np.max(track)),
        end_position_error_m=end_pos_err,
        end_angle_error_deg=end_ang_err,
        qp_fallbacks=c.qp_fallbacks,
        numerical_faults=c.numerical_faults,
        timing_errors=ctrl.timing.errors,
        problems=problems,
    )
    return np.array(mon.positions), np.array(mon.quats), report


def _failed_report(plan: DemoPlan, demo_no: int, problem: str) -> DemoReport:
    return DemoReport(
        demo=demo_no, group=plan.group, index=plan.index, attempt=plan.attempt, rows=0,
        duration_s=0.0, speed_limit=plan.timing.max_linear_velocity, collisions=0,
        contact_steps=0, limit_violations={}, min_joint_margin=0.0, max_velocity_ratio=0.0,
        max_torque_ratio=0.0, min_table_clearance=0.0, min_object_clearance=0.0,
        min_target_clearance=0.0, min_held_clearance=None, tracking_rms_m=0.0,
        tracking_max_m=0.0, end_position_error_m=0.0, end_angle_error_deg=0.0, qp_fallbacks=0,
        numerical_faults=0, timing_errors=0, problems=[problem],
    )  # fmt: skip


def report_dict(report: DemoReport) -> dict[str, Any]:
    out = asdict(report)
    out["clean"] = report.clean
    return out
