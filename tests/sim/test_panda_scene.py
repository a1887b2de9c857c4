"""Pinocchio and MuJoCo, both built from the same URDF, agree on kinematics and inertia."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app import pose_checks
from controller.quaternion import matrix_to_quat, quat_angle
from sim import panda_scene
from sim.panda_scene import build_scene


@pytest.fixture(scope="module")
def scene(robot_cfg):
    return build_scene(robot_cfg)


def random_configs(robot_cfg, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = np.array(robot_cfg.position_min), np.array(robot_cfg.position_max)
    return rng.uniform(lo, hi, size=(n, 7))


def test_scene_has_motors_at_torque_limits(scene, robot_cfg):
    m = scene.model
    assert m.nu == 7 and m.nq == 7 and m.nv == 7
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 1], robot_cfg.torque_limit)
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 0], -np.array(robot_cfg.torque_limit))
    assert m.opt.timestep == pytest.approx(0.001)
    assert len(scene.obstacle_mocap_ids) >= 4


def test_link_poses_and_mass_matrix_agree(scene, panda, robot_cfg):
    m = scene.model
    d = mujoco.MjData(m)
    pd = panda.new_data()
    worst_pos = worst_rot = worst_mass = 0.0
    for q in random_configs(robot_cfg, 100):
        d.qpos[scene.joint_qpos_adr] = q
        mujoco.mj_forward(m, d)
        pin.framesForwardKinematics(panda.model, pd, q)
        for name, body in scene.link_body_ids.items():
            oMf = pd.oMf[panda.model.getFrameId(name)]
            worst_pos = max(worst_pos, np.linalg.norm(oMf.translation - d.xpos[body]))
            worst_rot = max(worst_rot, quat_angle(matrix_to_quat(oMf.rotation), d.xquat[body]))
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        M_pin = pin.crba(panda.model, pd, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        worst_mass = max(worst_mass, np.linalg.norm(M_mj - M_pin) / np.linalg.norm(M_pin))
    print(
        f"\nworst link/TCP position {worst_pos:.2e} m, rotation {worst_rot:.2e} rad, "
        f"mass matrix relative {worst_mass:.2e}"
    )
    assert worst_pos < 1e-6
    assert worst_rot < 1e-6
    assert worst_mass < 1e-4


def test_gravity_terms_agree(scene, panda, robot_cfg):
    m = scene.model
    d = mujoco.MjData(m)
    pd = panda.new_data()
    for q in random_configs(robot_cfg, 20, seed=1):
        d.qpos[scene.joint_qpos_adr] = q
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        g = pin.computeGeneralizedGravity(panda.model, pd, q)
        np.testing.assert_allclose(d.qfrc_bias, g, atol=1e-6 * (1 + np.abs(g).max()))


def test_the_table_top_is_written_alike_everywhere(scene, robot_cfg):
    """The simulated table's top (the compiled MuJoCo box), the workspace check's copy and the
    shipped robot.yaml's table barrier are the same plane."""
    model, g = scene.model, scene.table_geom_id
    top = model.geom_pos[g][2] + model.geom_size[g][2]
    assert top == pytest.approx(panda_scene.TABLE_TOP_Z, abs=1e-12)
    assert pose_checks.TABLE_TOP_Z == panda_scene.TABLE_TOP_Z
    assert robot_cfg.qp.table_height == panda_scene.TABLE_TOP_Z
