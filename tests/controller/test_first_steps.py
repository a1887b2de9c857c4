"""Nothing compiles inside the loop: in a fresh process with an empty numba cache (a fresh
checkout), the controller compiles every kernel before its first step, so that the first steps
that take each fallback path (the barriers giving way, the braking QP, braking by clipping, a
non-finite state) add no compiled specialisation and take no compile time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

PROBE = textwrap.dedent(
    """
    import json, time
    import numpy as np
    from numba.core.registry import CPUDispatcher
    import controller.kernels, controller.spline_kernels, controller.step_arithmetic
    from controller.controller import CartesianController
    from geometry.spheres import Spheres
    from controller.pose_path import PosePath
    from controller.quaternion import matrix_to_quat
    from controller.robot_config import load_robot_config
    from controller.robot_model import build_robot_model

    def signatures():
        out = {}
        for mod in (controller.kernels, controller.spline_kernels, controller.step_arithmetic):
            for name, f in vars(mod).items():
                if isinstance(f, CPUDispatcher):
                    out[f"{mod.__name__}.{name}"] = len(f.signatures)
        return out

    cfg = load_robot_config(None)
    ctrl = CartesianController(cfg, build_robot_model(cfg), safety_margin=0.03)
    q = np.array(cfg.impedance.posture)
    ctrl.dyn.update(q, np.zeros(7))
    start = ctrl.dyn.tcp_pose
    goal = start + np.r_[0.1, 0.0, -0.1, 0, 0, 0, 0]
    ctrl.set_path(PosePath.from_waypoints(np.array([start, goal]), cfg.timing))
    before = signatures()
    tcp = ctrl.dyn.tcp_position.copy()
    inside = Spheres(tcp[None] + [0.0, 0.0, 0.02], -np.ones((1, 3)), np.zeros((1, 3)),
                           np.array([0.05]))
    steps, kinds = [], []
    def step(q, dq, obs):
        t = time.perf_counter()
        info = ctrl.step(q, dq, obs)
        steps.append(time.perf_counter() - t)
        return info
    for _ in range(3):  # the barriers give way: an obstacle inside the margin, closing
        kinds.append(step(q, np.zeros(7), inside).relaxed)
    ctrl.force_infeasible = True  # hard rows in contradiction: the braking QP
    for _ in range(3):
        info = step(q, np.zeros(7), inside)
        kinds.append(info.fallback and not info.relaxed)
    ctrl.force_infeasible = False
    step(np.full(7, np.nan), np.zeros(7), inside)  # a non-finite state: the last torque held
    brake = ctrl.qp.brake.violation  # the braking QP fails: brake by clipping
    brake.qp.settings.max_iter, brake.feasible_is_enough = 0, False
    ctrl.force_infeasible = True
    for _ in range(2):
        step(q, np.zeros(7), inside)
    print(json.dumps({"before": before, "after": signatures(), "max_step_s": max(steps),
                      "kinds": kinds, "counters": vars(ctrl.counters)}))
    """
)


def test_fallback_paths_in_a_fresh_process_compile_nothing(tmp_path: Path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         timeout=900, check=True)  # fmt: skip
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["kinds"] == [True] * 6  # each fallback path was taken
    c = r["counters"]
    assert c["relaxed"] == 3 and c["braked_by_clipping"] == 2 and c["numerical_faults"] == 1
    grown = {k: (r["before"][k], v) for k, v in r["after"].items() if v != r["before"][k]}
    assert not grown, f"kernels compiled inside the loop: {grown}"
    assert r["max_step_s"] < 0.1  # a compile takes seconds; a step, here, about a millisecond
