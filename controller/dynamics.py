"""Per-step rigid-body quantities of the arm from Pinocchio: M, C dq + g, TCP pose and Jacobian.

`RobotDynamics.update` refreshes its arrays in place: a caller that keeps one across steps
copies it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.kernels import read_dynamics
from controller.quaternion import matrix_to_quat
from controller.robot_model import RobotModel
from geometry.pose import Pose, pose

SE3_BYTES = 96  # one placement in Pinocchio's vector: the rotation (column-major), then translation


def frame_placements(model: pin.Model, data: pin.Data) -> np.ndarray:
    """(nframes, 12) a view of every frame's placement in `data` (row f: frame f's rotation,
    column-major, then its translation), which Pinocchio's algorithms update in place.

    `data.oMf` is one contiguous vector of placements; the view is checked against each frame
    read through the bindings (on a random configuration) and a copy-free view is refused
    (ValueError) if Pinocchio ever lays them out otherwise."""
    first = data.oMf[0].rotation
    view = np.lib.stride_tricks.as_strided(first, shape=(model.nframes, 12),
                                           strides=(SE3_BYTES, 8), writeable=False)  # fmt: skip
    pin.framesForwardKinematics(model, data, pin.randomConfiguration(model))
    for f in range(model.nframes):
        placement = data.oMf[f]
        if not (np.array_equal(view[f, :9], placement.rotation.ravel(order="F"))
                and np.array_equal(view[f, 9:], placement.translation)):  # fmt: skip
            raise ValueError("Pinocchio's frame placements are not one contiguous vector")
    return view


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
        self.frames = frame_placements(self.model, data)  # (nframes, 12), see frame_placements
        self._tcp_cols = int(self.model.frames[panda.tcp_frame_id].parentJoint)

    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Mass matrix, nonlinear effects C(q,dq) dq + g(q), placements and Jacobians at (q, dq)."""
        model, data = self.model, self.data
        self.q[:] = q
        self.dq[:] = dq
        pin.computeAllTerms(model, data, self.q, self.dq)  # M, nle, placements, data.J
        pin.computeJointJacobiansTimeVariation(model, data, self.q, self.dq)  # data.dJ
        pin.updateFramePlacements(model, data)
        # M (Pinocchio fills its upper triangle), nle, the world-frame joint Jacobians (spatial,
        # at the origin) and the TCP's pose and Jacobian, read in place in one compiled call
        read_dynamics(self._M_upper, self._nle, self._J, self._dJ, self.frames,
                      self.panda.tcp_frame_id, self._tcp_cols, self.M, self.nle, self.J_world,
                      self.dJ_world, self.J_tcp, self.tcp_position, self.tcp_rotation)  # fmt: skip

    @property
    def tcp_pose(self) -> Pose:
        """The TCP's pose at the last update."""
        return pose(self.tcp_position, matrix_to_quat(self.tcp_rotation))

    def frame_placement(self, frame_id: int) -> pin.SE3:
        return self.data.oMf[frame_id]
