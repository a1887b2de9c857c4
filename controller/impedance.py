"""Cartesian impedance law (docs/design.md section 5), in the world-aligned TCP frame.

tau = J^T (K e + D (v_d - v) + Lambda a_d) + N^T tau_null + C(q,dq) dq + g(q),
e = [p_d - p; log(R_d R^T)], Lambda = (J M^-1 J^T)^-1, D = 2 zeta sqrt(K Lambda_ii) per task axis
(critically damped for the arm's real task-space inertia: the plain law's D = 2 sqrt(K) assumes unit
mass, which over-damps the light wrist axes until the 1 kHz discretisation chatters), and the
dynamically consistent null-space projector N^T = I - J^T Lambda J M^-1 on a posture spring.
"""

from __future__ import annotations

import numpy as np

from controller.dynamics import RobotDynamics
from controller.kernels import impedance_step
from controller.path_timing import CartesianCommand
from controller.robot_config import ImpedanceGains


class ImpedanceLaw:
    """Computes the impedance torque for the current `RobotDynamics` and a `CartesianCommand`."""

    def __init__(self, gains: ImpedanceGains, singular_damping: float = 1e-4) -> None:
        k = np.array([gains.stiffness_translation] * 3 + [gains.stiffness_rotation] * 3)
        self.K = k
        self.zeta = gains.damping_ratio
        self.Kn = gains.nullspace_stiffness
        self.Dn = 2.0 * gains.nullspace_damping_ratio * np.sqrt(gains.nullspace_stiffness)
        self.posture = np.array(gains.posture)
        self.singular_damping = singular_damping
        self.error = np.zeros(6)  # last pose error [m; rad], for logging
        self.task_metric = np.zeros((7, 7))  # J^T Lambda J of the last call (for the safety QP)

    def torque(self, dyn: RobotDynamics, cmd: CartesianCommand) -> np.ndarray:
        """The torque towards the commanded pose, twist and acceleration (one compiled call);
        keeps the pose error in `error` and J^T Lambda J in `task_metric`."""
        return impedance_step(
            dyn.J_tcp, dyn.M, dyn.nle, dyn.q, dyn.dq, dyn.tcp_position, dyn.tcp_rotation,
            cmd.position, cmd.quat, cmd.lin_vel, cmd.ang_vel, cmd.lin_acc, cmd.ang_acc, self.K,
            self.zeta, self.Kn, self.Dn, self.posture, self.singular_damping, self.error,
            self.task_metric,
        )  # fmt: skip
