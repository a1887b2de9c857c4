"""Lock-step is reproducible: the same scenario and seed, run twice in fresh processes, give the
same summary.json and log.npz to the byte, wall-clock fields aside, with and without the video,
on a scenario whose barriers give way thousands of times (a run drawn by the campaign, kept as a
regression scenario)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.run_output import without_wall_clock

SCENARIO = Path(__file__).parents[1] / "data" / "campaign" / "grasp_s3_r0007.yaml"


def _run(out: Path, *extra: str, hash_seed: str = "0") -> tuple[dict, dict]:
    """run-controller in a fresh process; the hash seed moves what the process allocates where
    (runs in two processes with different seeds used to differ from their first step)."""
    code = "import sys; from app.cli import run_controller; sys.exit(run_controller(sys.argv[1:]))"
    subprocess.run([sys.executable, "-c", code, "--scenario", str(SCENARIO), "--seed", "7",
                    "--out", str(out), "--quiet", *extra],
                   check=True, capture_output=True, timeout=900,
                   env={**os.environ, "PYTHONHASHSEED": hash_seed})  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "log.npz") as f:
        log = {k: f[k] for k in f.files}
    return without_wall_clock(summary, log)


@pytest.mark.slow
def test_the_same_run_twice_is_the_same_to_the_byte(tmp_path):
    a_summary, a_log = _run(tmp_path / "a", "--no-video")
    b_summary, b_log = _run(tmp_path / "b", hash_seed="1")  # with the video, where it renders
    c = a_summary["control"]
    assert c["qp_relaxed"] > 1000  # the least-violation QP and its polish, step after step
    assert a_summary == b_summary
    assert a_log.keys() == b_log.keys()
    for k in a_log:
        assert a_log[k].dtype == b_log[k].dtype and a_log[k].shape == b_log[k].shape, k
        assert a_log[k].tobytes() == b_log[k].tobytes(), k
