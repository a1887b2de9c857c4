"""app.geodesic_setup: a geodesic scenario's planner refines its curves as `path` says (none by
default: the re-plans stay fast), and a bad `path.refine_iterations` is refused by name."""

from __future__ import annotations

import pytest
import yaml

from app.geodesic_setup import skill_planner
from model.config_io import CONFIG_DIR, ConfigError
from sim.scenario import load_scenario


def test_refinement_as_the_scenario_says():
    sc = load_scenario("grasp_free")
    assert skill_planner(sc, "grasp_free").planner.refine_iterations == 0
    path = sc.path.model_copy(update={"refine_iterations": 4})
    sp = skill_planner(sc.model_copy(update={"path": path}), "grasp_free")
    assert sp.planner.refine_iterations == 4


@pytest.mark.parametrize("value", [-1, 1.5, "many", 101])
def test_bad_refinement_is_refused(tmp_path, value):
    data = yaml.safe_load((CONFIG_DIR / "scenarios" / "grasp_free.yaml").read_text())
    data["path"]["refine_iterations"] = value
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as exc:
        load_scenario(str(f))
    msg = str(exc.value)
    assert "bad.yaml" in msg and "refine_iterations" in msg and "\n" not in msg
