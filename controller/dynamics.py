"""Per-step rigid-body quantities of the arm from Pinocchio: M, C dq + g, TCP pose and Jacobian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.kernels import symmetric_from_upper
from controller.quaternion import matrix_to_quat
from controller.robot_model import RobotModel
from geometry.pose import Pose, pose

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotDynamics:
    """Holds one Pinocchio `Data` and refreshes it once per control step with `update(q, dq)`."""

    def __init__(self, panda: RobotModel) -> None:
        self.panda = panda
        self.model = panda.model
        self.data = panda.new_data()
        self.q = np.zeros(self.model.nq)
        self.dq = np.zeros(self.model.nv)
        self.M = np.eye(self.model.nv)
        self.nle = np.zeros(self.model.nv)
        self.tcp_position = np.zeros(3)
        self.tcp_rotation = np.eye(3)
        self.J_tcp = np.zeros((6, self.model.nv))
        self.J_world = np.zeros((6, self.model.nv))
        self.dJ_world = np.zeros((6, self.model.nv))
        # views of Pinocchio's own memory, which its algorithms fill in place: read each step
        # without the bindings' accessors
        data = self.data
        self._M_upper, self._nle, self._J, self._dJ = data.M, data.nle, data.J, data.dJ
        self._tcp = data.oMf[panda.tcp_frame_id]

    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Mass matrix, nonlinear effects C(q,dq) dq + g(q), placements and Jacobians at (q, dq)."""
        model, data = self.model, self.data
        self.q[:] = q
        self.dq[:] = dq
        pin.computeAllTerms(model, data, self.q, self.dq)  # M, nle, placements, data.J
        pin.computeJointJacobiansTimeVariation(model, data, self.q, self.dq)  # data.dJ
        pin.updateFramePlacements(model, data)
        M = np.empty((model.nv, model.nv))
        symmetric_from_upper(self._M_upper, M)  # Pinocchio fills M's upper triangle
        self.M = M
        self.nle = self._nle.copy()
        tcp = self._tcp
        self.tcp_position = tcp.translation.copy()
        self.tcp_rotation = tcp.rotation.copy()
        self.J_tcp = pin.getFrameJacobian(model, data, self.panda.tcp_frame_id, LWA)
        self.J_world = self._J.copy()  # world-frame joint Jacobians (spatial, at the origin)
        self.dJ_world = self._dJ.copy()

    @property
    def tcp_pose(self) -> Pose:
        """The TCP's pose at the last update."""
        return pose(self.tcp_position, matrix_to_quat(self.tcp_rotation))

    def frame_placement(self, frame_id: int) -> pin.SE3:
        return self.data.oMf[frame_id]
