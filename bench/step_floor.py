"""The control step's floor: the library calls one step makes, replayed back to back.

While bench/control_step.py runs the controller, `FloorRecorder` keeps what each step handed to
its libraries: the joint state Pinocchio evaluates, Ruckig's input, the capsule-sphere pairs the
step gave python-fcl (with both shapes' placements: only overlapping pairs go to FCL, the broad
phase measuring the others in closed form) and the strict ProxSuite QP's problem. `replay`
then makes exactly those calls again, step after step, with nothing between them: Pinocchio's
computeAllTerms, computeJointJacobiansTimeVariation and updateFramePlacements
(controller.dynamics), one Ruckig update, placing and measuring each FCL pair
(controller.link_distances), and ProxSuite's update and solve of the same QP warm-started from
the previous step's answer (controller.slack_qp). The time of each replayed step is what the
step cannot go below with these libraries called one by one from Python; the step's own time
over it is the glue's share.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import fcl
import numpy as np
import pinocchio as pin
from ruckig import InputParameter, OutputParameter, Ruckig

from controller.controller import CartesianController
from controller.kernels import broad_phase
from controller.link_distances import TOUCHING
from controller.proxsuite_build import proxqp
from controller.robot_model import RobotModel
from geometry.spheres import Spheres

FLOOR_PARTS = ("pinocchio", "ruckig", "fcl", "qp")
RUCKIG_FIELDS = ("current_position", "current_velocity", "current_acceleration",
                 "target_position", "target_velocity", "target_acceleration",
                 "max_velocity", "max_acceleration", "max_jerk")  # fmt: skip


@dataclass
class StepCalls:
    """What one control step handed to its libraries."""

    q: np.ndarray
    dq: np.ndarray
    ruckig: dict[str, list[float]]  # the input parameter's fields before the step's update
    capsule: np.ndarray  # (n,) the FCL pairs' capsule indices (the overlapping pairs)
    sphere: np.ndarray  # (n,) and obstacle indices
    capsule_centre: np.ndarray  # (C, 3) every capsule's placement
    capsule_rotation: np.ndarray  # (C, 3, 3)
    sphere_centre: np.ndarray  # (K, 3)
    sphere_radius: np.ndarray  # (K,)
    qp: tuple[np.ndarray, ...]  # (H, g, C, l, u, l_box, u_box) of the strict QP
    answer: np.ndarray  # the strict QP's answer in the step


class FloorRecorder:
    """Call `before(ctrl)` and `after(ctrl, obstacles)` around each `ctrl.step`."""

    def __init__(self) -> None:
        self.steps: list[StepCalls] = []
        self._ruckig: dict[str, list[float]] = {}

    def before(self, ctrl: CartesianController) -> None:
        inp = ctrl.timing.ruckig_input
        self._ruckig = {k: list(getattr(inp, k)) for k in RUCKIG_FIELDS}

    def after(self, ctrl: CartesianController, obstacles: Spheres) -> None:
        d, cfg = ctrl.distances, ctrl.cfg.qp
        if len(obstacles):
            caps, obst, exact = broad_phase(
                d.a_world, d.b_world, d.radius, obstacles.position, obstacles.radius,
                cfg.influence_distance, cfg.max_distance_rows,
                len(d.radius) if cfg.max_pairs_per_obstacle is None else cfg.max_pairs_per_obstacle,
            )  # fmt: skip
            touching = exact <= TOUCHING  # the pairs the step hands to python-fcl
            caps, obst = caps[touching], obst[touching]
        else:
            caps = obst = np.zeros(0, dtype=np.int64)
        s = ctrl.qp.strict
        # the step sets max_velocity (the speed cap) before its update; the rest as found
        self._ruckig["max_velocity"] = list(ctrl.timing.ruckig_input.max_velocity)
        self.steps.append(StepCalls(
            q=ctrl.dyn.q.copy(), dq=ctrl.dyn.dq.copy(), ruckig=self._ruckig,
            capsule=np.asarray(caps).copy(), sphere=np.asarray(obst).copy(),
            capsule_centre=0.5 * (d.a_world + d.b_world),
            capsule_rotation=d.capsule_rotation.copy(),
            sphere_centre=np.array(obstacles.position, dtype=float).reshape(-1, 3),
            sphere_radius=np.array(obstacles.radius, dtype=float),
            qp=tuple(a.copy() for a in (s.H, s.g, s.C, s.l, s.u, s.l_box, s.u_box)),
            answer=np.array(s.qp.results.x, dtype=float),
        ))  # fmt: skip


def replay(steps: list[StepCalls], ctrl: CartesianController, panda: RobotModel
           ) -> dict[str, np.ndarray]:  # fmt: skip
    """Each recorded step's library calls made again, back to back: per step the total and
    each library's time (us), and the replayed QP's answer (`answer`, (n, nv); read after the
    step's timing)."""
    model, data = panda.model, panda.new_data()
    d = ctrl.distances
    capsules = [fcl.CollisionObject(fcl.Capsule(float(r), float(np.linalg.norm(b - a))),
                                    fcl.Transform())
                for r, a, b in zip(d.radius, d.a_local, d.b_local, strict=True)]  # fmt: skip
    spheres: dict[float, fcl.CollisionObject] = {}
    signed = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)
    otg, inp, out = Ruckig(1, ctrl.timing.dt), InputParameter(1), OutputParameter(1)
    s = ctrl.qp.strict
    qp = proxqp.dense.QP(s.n, 0, s.m, True, proxqp.dense.HessianType.Dense,
                         proxqp.dense.DenseBackend.PrimalDualLDLT)  # fmt: skip
    mine, theirs = qp.settings, s.qp.settings
    mine.eps_abs, mine.eps_rel, mine.eps_primal_inf = theirs.eps_abs, 0.0, theirs.eps_primal_inf
    mine.max_iter, mine.max_iter_in, mine.verbose = theirs.max_iter, theirs.max_iter_in, False
    qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
    qp.init(*steps[0].qp[:2], None, None, *steps[0].qp[2:])
    qp.solve()
    qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    n = len(steps)
    times = {p: np.zeros(n) for p in ("total", *FLOOR_PARTS)}
    answers = np.zeros((n, s.n))
    for i, st in enumerate(steps):
        for k, v in st.ruckig.items():  # the input as the step found it (not timed)
            setattr(inp, k, v)
        objs = []
        for r in st.sphere_radius.tolist():
            if r not in spheres:
                spheres[r] = fcl.CollisionObject(fcl.Sphere(r), fcl.Transform())
            objs.append(spheres[r])
        H, g, C, lo, hi, lb, ub = st.qp
        t0 = time.perf_counter()
        pin.computeAllTerms(model, data, st.q, st.dq)
        pin.computeJointJacobiansTimeVariation(model, data, st.q, st.dq)
        pin.updateFramePlacements(model, data)
        t1 = time.perf_counter()
        otg.update(inp, out)
        t2 = time.perf_counter()
        if len(st.capsule):  # each sphere once, as the step places them for overlapping pairs
            for obj, centre in zip(objs, st.sphere_centre, strict=True):
                obj.setTranslation(centre)
        placed = set()
        for c, k in zip(st.capsule.tolist(), st.sphere.tolist(), strict=True):
            cap = capsules[c]
            if c not in placed:  # each capsule once, as the step places them
                cap.setRotation(st.capsule_rotation[c])
                cap.setTranslation(st.capsule_centre[c])
                placed.add(c)
            fcl.distance(cap, objs[k], signed, fcl.DistanceResult())
        t3 = time.perf_counter()
        qp.update(H, g, None, None, C, lo, hi, lb, ub, update_preconditioner=False)
        qp.solve()
        t4 = time.perf_counter()
        for p, a, b in zip(FLOOR_PARTS, (t0, t1, t2, t3), (t1, t2, t3, t4), strict=True):
            times[p][i] = (b - a) * 1e6
        times["total"][i] = (t4 - t0) * 1e6
        answers[i] = qp.results.x
    return {**times, "answer": answers}
