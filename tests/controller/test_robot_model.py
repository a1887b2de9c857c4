"""The Pinocchio models and the robot files (the Panda's, the FR3's) agree with their URDFs and
the datasheets."""

from __future__ import annotations

import numpy as np
import pytest

from controller.robot_config import load_robot_config
from controller.robot_model import arm_links, build_robot_model, urdf_joint_limits
from model.config_io import CONFIG_DIR

ROBOTS = ("panda", "fr3")
# the datasheets' joint velocity limits (rad/s)
DATASHEET_VELOCITY = {"panda": [2.175] * 4 + [2.61] * 3, "fr3": [2.62] * 4 + [5.26, 4.18, 5.26]}


def _cfg(robot: str):
    return load_robot_config(CONFIG_DIR / "robots" / f"{robot}.yaml")


@pytest.mark.parametrize("robot", ROBOTS)
def test_config_limits_are_the_urdf_limits(robot):
    cfg = _cfg(robot)
    assert cfg.description == robot
    lo, hi = urdf_joint_limits(cfg)
    np.testing.assert_allclose(cfg.position_min, lo)
    np.testing.assert_allclose(cfg.position_max, hi)
    np.testing.assert_allclose(cfg.velocity_limit, DATASHEET_VELOCITY[robot])
    np.testing.assert_allclose(cfg.torque_limit, [87.0] * 4 + [12.0] * 3)
    assert cfg.torque_rate_limit == 1000.0


@pytest.mark.parametrize("robot", ROBOTS)
def test_reduced_model_has_seven_joints_and_every_frame(robot):
    cfg = _cfg(robot)
    model = build_robot_model(cfg)
    assert model.model.nq == 7 and model.model.nv == 7
    assert model.model.frames[model.tcp_frame_id].name == cfg.tcp_frame
    assert set(model.link_frame_ids) == set(arm_links(cfg))
    assert {c.link for c in cfg.capsules} == set(arm_links(cfg))  # every link has a capsule


@pytest.mark.parametrize("robot", ROBOTS)
def test_posture_is_within_the_limits(robot):
    cfg = _cfg(robot)
    q = np.array(cfg.impedance.posture)
    assert np.all(q > np.array(cfg.position_min)) and np.all(q < np.array(cfg.position_max))


def test_ik_reaches_a_pose(panda, robot_cfg):
    import pinocchio as pin

    from controller.ik import solve_ik
    from controller.quaternion import quat_to_matrix

    R = quat_to_matrix(np.array([0.0, 0.92388, 0.38268, 0.0]))
    p = np.array([0.45, -0.2, 0.3])
    lo, hi = np.array(robot_cfg.position_min), np.array(robot_cfg.position_max)
    q = solve_ik(panda, p, R, np.array(robot_cfg.impedance.posture), lo, hi)
    data = panda.new_data()
    pin.framesForwardKinematics(panda.model, data, q)
    oMf = data.oMf[panda.tcp_frame_id]
    np.testing.assert_allclose(oMf.translation, p, atol=1e-6)
    np.testing.assert_allclose(oMf.rotation, R, atol=1e-6)
    assert np.all(q >= lo) and np.all(q <= hi)
