"""Bad YAML is rejected with one line naming the file, the key and the reason."""

from __future__ import annotations

import pytest

from controller.robot_config import RobotConfig, load_robot_config
from model.config_io import ConfigError, load_config
from sim.scenario import Scenario


def _write(tmp_path, text: str):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("name: [unclosed", "YAML syntax error"),
        ("- just\n- a list\n", "expected a mapping"),
        ("name: x\nduration: .nan\n", "duration: must be a finite number"),
        ("name: x\nduration: -1\n", "duration: Input should be greater than 0"),
        ("name: x\nbogus: 1\n", "bogus: unknown key"),
    ],
)
def test_bad_scenario_yaml_names_file_key_reason(tmp_path, text, expect):
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_config(p, Scenario)
    msg = str(err.value)
    assert msg.startswith(str(p)) and expect in msg and "\n" not in msg


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_config(tmp_path / "nope.yaml", Scenario)


def test_robot_config_rejects_zero_torque_limit(tmp_path, robot_cfg):
    import yaml

    from model.config_io import CONFIG_DIR

    data = yaml.safe_load((CONFIG_DIR / "robots" / "panda.yaml").read_text())
    data["torque_limit"][2] = 0.0
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"torque_limit\[2\]: Input should be greater than 0"):
        load_robot_config(p)
    assert isinstance(robot_cfg, RobotConfig)
