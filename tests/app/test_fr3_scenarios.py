"""Every shipped scenario on the FR3 (configs/robots/fr3.yaml), lock-step in MuJoCo: the skills
are poses of the TCP, so they run on either arm, and each succeeds as it does on the Panda (goal
within 1 cm and 5 degrees, no collision, clearance at least the margin minus 2 mm, no limit
violation, no NaN)."""

from __future__ import annotations

import numpy as np
import pytest

from app.run_scenario import run_scenario
from controller.robot_config import load_robot_config
from controller.robot_model import build_robot_model
from model.config_io import CONFIG_DIR
from sim.scenario import SCENARIO_DIR, load_scenario
from tests.app.scenario_checks import check_success

SHIPPED = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


@pytest.fixture(scope="module")
def fr3_cfg():
    return load_robot_config(CONFIG_DIR / "robots" / "fr3.yaml")


def test_the_fr3_is_not_the_panda(fr3_cfg, robot_cfg):
    """The two models differ where the arms do (joint 6's range, the wrist's speeds)."""
    assert fr3_cfg.description == "fr3" and robot_cfg.description == "panda"
    assert fr3_cfg.position_min[5] > robot_cfg.position_min[5] + 0.4
    assert fr3_cfg.velocity_limit[4] > 2 * robot_cfg.velocity_limit[4]
    q = np.array(robot_cfg.impedance.posture)
    fr3, panda = build_robot_model(fr3_cfg), build_robot_model(robot_cfg)
    assert fr3.model.nq == panda.model.nq == 7
    assert not np.allclose(fr3.model.inertias[4].mass, panda.model.inertias[4].mass)
    assert np.all(q > np.array(fr3_cfg.position_min))


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenario_succeeds_on_the_fr3(fr3_cfg, name):
    s = run_scenario(load_scenario(name), fr3_cfg, 0, progress=False).summary
    print(f"\n{name} on the FR3: goal {1e3 * s['goal_position_error_m']:.1f} mm, clearance "
          f"{s['min_clearance_m']}, qp fallbacks {s['control']['qp_fallbacks']}")  # fmt: skip
    check_success(s)
