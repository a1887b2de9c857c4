"""Per-step rigid-body quantities of the arm from Pinocchio: M, C dq + g, TCP pose and Jacobian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.robot_model import PandaModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotDynamics:
    """Holds one Pinocchio `Data` and refreshes it once per control step with `update(q, dq)`."""

    def __init__(self, panda: PandaModel) -> None:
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
        self._lower = np.tril_indices(self.model.nv, -1)  # Pinocchio fills M's upper triangle

    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Mass matrix, nonlinear effects C(q,dq) dq + g(q), placements and Jacobians at (q, dq)."""
        model, data = self.model, self.data
        self.q[:] = q
        self.dq[:] = dq
        pin.computeAllTerms(model, data, self.q, self.dq)  # M, nle, placements, data.J
        pin.computeJointJacobiansTimeVariation(model, data, self.q, self.dq)  # data.dJ
        pin.updateFramePlacements(model, data)
        M = data.M.copy()
        M[self._lower] = M.T[self._lower]
        self.M = M
        self.nle = data.nle.copy()
        oMf = data.oMf[self.panda.tcp_frame_id]
        self.tcp_position = oMf.translation.copy()
        self.tcp_rotation = oMf.rotation.copy()
        self.J_tcp = pin.getFrameJacobian(model, data, self.panda.tcp_frame_id, LWA)
        self.J_world = data.J.copy()  # world-frame joint Jacobians (spatial, at the origin)
        self.dJ_world = data.dJ.copy()

    def frame_placement(self, frame_id: int) -> pin.SE3:
        return self.data.oMf[frame_id]
