"""The arm in Pinocchio (the Panda or the FR3): 7 joints, fingers locked open, frames for the TCP
and every link."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.robot_config import RobotConfig
from controller.robot_description import description


@dataclass(frozen=True)
class RobotModel:
    """A reduced Pinocchio model of the arm with the frame ids the controller uses."""

    model: pin.Model
    tcp_frame_id: int
    link_frame_ids: dict[str, int]

    @property
    def nq(self) -> int:
        return self.model.nq

    def new_data(self) -> pin.Data:
        return self.model.createData()


def arm_links(cfg: RobotConfig) -> tuple[str, ...]:
    """The links that carry a collision capsule, base to hand, of the configured robot."""
    return description(cfg.description).links


def urdf_joint_limits(cfg: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
    """Arm joint position limits as written in the robot's URDF (lower, upper)."""
    full = pin.buildModelFromUrdf(str(description(cfg.description).urdf))
    lo, hi = [], []
    for name in cfg.joint_names:
        jid = full.getJointId(name)
        idx = full.joints[jid].idx_q
        lo.append(full.lowerPositionLimit[idx])
        hi.append(full.upperPositionLimit[idx])
    return np.array(lo), np.array(hi)


def build_robot_model(cfg: RobotConfig) -> RobotModel:
    """Load the robot's URDF and lock the finger joints at `cfg.finger_opening`."""
    full = pin.buildModelFromUrdf(str(description(cfg.description).urdf))
    q_ref = pin.neutral(full)
    lock_ids = []
    for name in cfg.finger_joints:
        jid = full.getJointId(name)
        if jid >= full.njoints:
            raise ValueError(f"robot config: finger_joints: {name!r} is not in the URDF")
        q_ref[full.joints[jid].idx_q] = cfg.finger_opening
        lock_ids.append(jid)
    model = pin.buildReducedModel(full, lock_ids, q_ref)
    if any(cfg.armature):  # Pinocchio's algorithms add it to the mass matrix's diagonal
        model.armature[:] = np.array(cfg.armature, dtype=float)
    names = [model.names[j] for j in range(1, model.njoints)]
    if tuple(names) != tuple(cfg.joint_names):
        raise ValueError(f"robot config: joint_names {cfg.joint_names} differ from URDF {names}")
    if not model.existFrame(cfg.tcp_frame):
        raise ValueError(f"robot config: tcp_frame {cfg.tcp_frame!r} is not a URDF frame")
    links = {name: model.getFrameId(name) for name in arm_links(cfg) if model.existFrame(name)}
    for i, c in enumerate(cfg.capsules):
        if c.link not in links:
            raise ValueError(f"robot config: capsules[{i}].link: {c.link!r} is not an arm link")
    return RobotModel(
        model=model, tcp_frame_id=model.getFrameId(cfg.tcp_frame), link_frame_ids=links
    )
