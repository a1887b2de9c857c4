"""Property-based: malformed skill YAML (configs/skills/grasp.yaml and pour.yaml mutated) given to
`geoskill demos` (in-process) gets exit code 2, one line naming the file and the key, no
traceback and no dataset written. The checks of the skill's `scene`, `demos`, `model` and
`training` sections all run (load_skill, demo_parts, check_timing); a skill that got past them
would reach the recording, which the test replaces by a failure."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from app.demos_cli import demos_main
from model.config_io import CONFIG_DIR
from tests.bad_input import (
    mutated_file_check,
    run_examples,
    yaml_mutations,
)

SKILLS = ("grasp", "pour")
REQUIRED = [
    ("name",),
    ("scene",),
    ("demos",),
    ("demos", "type"),
    ("demos", "timing"),
    ("demos", "timing", "speed"),
    ("demos", "reach", "duration"),
    ("demos", "grasp", "height"),
    ("demos", "start", "centres"),
    ("scene", "objects", 0, "radius"),
    ("scene", "objects", 0, "position"),
]
POSITIVE = [
    ("demos", "count"),
    ("demos", "timing", "speed"),
    ("demos", "timing", "acceleration"),
    ("demos", "timing", "jerk"),
    ("demos", "reach", "duration"),
    ("demos", "grasp", "approach_duration"),
    ("scene", "objects", 0, "radius"),
    ("scene", "objects", 0, "height"),
    ("model", "latent_dim"),
    ("model", "rbf_centres"),
    ("model", "rbf_bandwidth_scale"),
    ("training", "epochs"),
    ("training", "batch_size"),
    ("training", "learning_rate"),
]
FIXED = ("position", "centres", "ik_seed", "offset", "hidden")  # lists of a fixed length


def _fixed(path: tuple) -> bool:
    return any(isinstance(p, str) and p in FIXED for p in path) and "hidden" not in path


@pytest.fixture
def no_recording(monkeypatch, tmp_path):
    """Work in tmp_path with the recording (after every check) replaced by a failure."""
    import app.record_demos as record_demos

    def accepted(skill, robot_cfg, seed=0, progress=True):
        source = record_demos.skill_source(skill)
        spec = record_demos.demo_parts(skill, source)[1]
        record_demos.check_timing(spec, robot_cfg, source)
        raise AssertionError("the bad skill was accepted: the recording was reached")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(record_demos, "record_skill_detailed", accepted)
    return tmp_path


def test_malformed_skill_yaml(no_recording):
    folder: Path = no_recording
    strategies = [
        yaml_mutations(
            (CONFIG_DIR / "skills" / f"{s}.yaml").read_text(), REQUIRED, POSITIVE, _fixed
        ).map(lambda m, s=s: (s, m))
        for s in SKILLS
    ]
    out = folder / "demos.npz"

    def nothing_written(folder: Path) -> None:
        assert not out.exists() and not list(folder.iterdir()), "output left behind"

    check = mutated_file_check(
        folder, demos_main, "geoskill demos",
        lambda f: ["--skill", str(f), "--out", str(out), "--quiet"], nothing_written,
    )  # fmt: skip
    assert run_examples(st.one_of(strategies), check, 150) >= 150
