"""A wheel install works on its own: the project built as a wheel and installed into a folder
of its own, outside the repository, finds its configs and shipped skills as package data
(importlib.resources) and runs a scripted and a geodesic scenario to success."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RUN = """
import sys
import controller, configs, model
site = sys.argv[1]
for m in (controller, configs, model):
    assert m.__file__.startswith(site), (m.__name__, m.__file__)
from app.cli import run_controller
sys.exit(run_controller(["--scenario", sys.argv[2], "--out", sys.argv[3], "--quiet",
                         "--no-video"]))
"""


@pytest.mark.slow
def test_a_wheel_installed_elsewhere_runs_scenarios(tmp_path):
    dist, site = tmp_path / "dist", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(dist), str(ROOT)], check=True)  # fmt: skip
    wheel = next(dist.glob("geoskill-*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(site), str(wheel)], check=True)  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(site)}
    for scenario in ("scripted_free", "grasp_free"):
        out = tmp_path / scenario
        done = subprocess.run([sys.executable, "-c", RUN, str(site), scenario, str(out)],
                              cwd=tmp_path, env=env, capture_output=True, text=True)  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        summary = json.loads((out / "summary.json").read_text())
        assert summary["success"], summary
