"""Shared fixtures: the robot config, the Pinocchio model and the MuJoCo scene (real components)."""

from __future__ import annotations

import pytest

# ProxSuite's portable build, before any test module imports proxsuite itself (qpsolvers does)
import controller.proxsuite_build  # noqa: F401
from controller.robot_config import RobotConfig, load_robot_config
from controller.robot_model import RobotModel, build_robot_model


@pytest.fixture(scope="session")
def robot_cfg() -> RobotConfig:
    return load_robot_config()


@pytest.fixture(scope="session")
def panda(robot_cfg: RobotConfig) -> RobotModel:
    return build_robot_model(robot_cfg)
