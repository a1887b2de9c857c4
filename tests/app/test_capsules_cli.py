"""`geoskill capsules`: the fitted block for a robot's file; bad arguments refused in one line."""

from __future__ import annotations

import pytest
import yaml

from app.capsules_cli import capsules_main
from app.cli import geoskill


def test_the_fitted_block_is_a_robot_files_capsules(tmp_path, capsys):
    out = tmp_path / "fr3_capsules.yaml"
    assert geoskill(["capsules", "--robot", "fr3", "--out", str(out)]) == 0
    capsules = yaml.safe_load(out.read_text())["capsules"]
    links = {c["link"] for c in capsules}
    assert {f"fr3_link{k}" for k in range(8)} <= links  # every arm link of the FR3
    assert all(c["radius"] > 0 and len(c["a"]) == len(c["b"]) == 3 for c in capsules)
    assert f"wrote {out}" in capsys.readouterr().out


def test_bad_arguments_are_refused_in_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        capsules_main(["--robot", "ur5"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--robot" in err and "ur5" in err
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert capsules_main(["--out", str(blocked / "caps.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err and "not a directory" in err
    assert not (blocked.parent / "caps.yaml").exists()
