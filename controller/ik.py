"""Inverse kinematics of the TCP pose (damped least squares on SE(3)), for start configurations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.robot_model import RobotModel


class IKError(ValueError):
    """The pose could not be reached within the joint limits."""


def solve_ik(
    panda: RobotModel,
    position: np.ndarray,
    rotation: np.ndarray,
    q_init: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    tol: float = 1e-6,
    iters: int = 500,
    damping: float = 1e-6,
) -> np.ndarray:
    """Joint configuration whose TCP is at (position, rotation), starting from `q_init`."""
    model, data = panda.model, panda.new_data()
    target = pin.SE3(rotation, position)
    q = np.clip(np.array(q_init, dtype=float), q_min, q_max)
    for _ in range(iters):
        pin.framesForwardKinematics(model, data, q)
        cur = data.oMf[panda.tcp_frame_id]
        err = pin.log6(cur.actInv(target)).vector  # in the TCP frame
        if np.linalg.norm(err) < tol:
            return q
        J = pin.computeFrameJacobian(model, data, q, panda.tcp_frame_id, pin.LOCAL)
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
        q = np.clip(q + dq, q_min, q_max)
    raise IKError(f"IK did not converge (residual {np.linalg.norm(err):.2e})")
