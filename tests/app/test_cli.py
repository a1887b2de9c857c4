"""run-controller: bad input gets one line, exit code 2 and no run folder; a run writes both."""

from __future__ import annotations

import json
import re

import numpy as np
import yaml

from app.cli import run_controller
from app.geodesic_setup import PATH_SAMPLES


def test_unknown_scenario_exits_2_without_output(tmp_path, capsys):
    out = tmp_path / "run"
    assert run_controller(["--scenario", "no_such_scenario", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "no_such_scenario.yaml: file not found" in err and "\n" not in err
    assert not out.exists()


def test_a_run_folder_that_is_not_empty_is_refused_and_left_alone(tmp_path, capsys):
    out = tmp_path / "old_run"
    out.mkdir()
    (out / "video.mp4").write_bytes(b"an earlier run's")
    assert run_controller(["--scenario", "scripted_free", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"--out: {out}: is not empty" in err and "\n" not in err
    assert [f.name for f in out.iterdir()] == ["video.mp4"]
    assert (out / "video.mp4").read_bytes() == b"an earlier run's"


def test_bad_argument_exits_2(capsys):
    try:
        run_controller(["--seed", "abc"])
    except SystemExit as e:
        assert e.code == 2
    assert "--seed" in capsys.readouterr().err


def test_bad_quaternion_in_scenario(tmp_path, capsys):
    from model.config_io import CONFIG_DIR

    text = (CONFIG_DIR / "scenarios" / "scripted_free.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        text.replace("[0.30, 0.0, 0.50, 0.0, 1.0, 0.0, 0.0]", "[0.3, 0, 0.5, 0, 2, 0, 0]")
    )
    assert run_controller(["--scenario", str(bad), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unit length" in err and str(bad) in err
    assert not (tmp_path / "r").exists()


def test_run_writes_summary_and_log(tmp_path, robot_cfg):
    scenario = tmp_path / "short.yaml"
    from model.config_io import CONFIG_DIR

    text = (CONFIG_DIR / "scenarios" / "scripted_crossing_obstacle.yaml").read_text()
    scenario.write_text(text.replace("duration: 10.0", "duration: 0.5"))
    out = tmp_path / "run"
    assert run_controller(["--scenario", str(scenario), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for key in (
        "scenario", "seed", "success", "duration_s", "goal_position_error_m",
        "goal_orientation_error_deg", "collisions", "min_clearance_m", "safety_margin_m",
        "tracking_rms_m", "limit_violations", "control",
    ):  # fmt: skip
        assert key in s
    assert set(s["limit_violations"]) == {"joint_position", "joint_velocity", "torque"}
    assert {"steps", "step_us_p50", "step_us_p99", "step_us_max", "deadline_misses",
            "qp_fallbacks"} <= set(s["control"])  # fmt: skip
    assert s["control"]["steps"] == 500
    log = np.load(out / "log.npz")
    for key in ("q", "dq", "tau", "command_pose", "tcp_pose", "clearance"):
        assert log[key].shape[0] == 500


def test_geodesic_run_writes_the_planner_figures_and_video(tmp_path, capsys):
    """A geodesic scenario's run folder: summary with `skill` and `planner`, the log, the four
    figures, and video.mp4 or one line saying why there is none."""
    from model.config_io import CONFIG_DIR

    text = (CONFIG_DIR / "scenarios" / "grasp_moving_obstacle.yaml").read_text()
    scenario = tmp_path / "short.yaml"
    scenario.write_text(re.sub(r"(?m)^duration: .*$", "duration: 1.5", text))
    out = tmp_path / "run"
    assert run_controller(["--scenario", str(scenario), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["skill"] == "grasp"
    p = s["planner"]
    assert {"replans", "replan_ms_p50", "replan_ms_p99", "replan_ms_max", "late_plans",
            "kept"} <= set(p)  # fmt: skip
    # the first plan, then re-plans or requests that kept a path still clear
    assert p["replans"] + p["kept"] >= 2 and p["replan_ms_p50"] > 0
    log = np.load(out / "log.npz")
    assert log["latent_curves"].shape[1:] == (PATH_SAMPLES, 2)
    for name in ("latent", "clearance", "tracking", "torques"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    err = capsys.readouterr().err
    assert (out / "video.mp4").exists() or "no video:" in err
    assert not list(tmp_path.glob(".run.*"))  # no temporary folder left behind


def test_viewer_without_a_display_says_so_and_runs_headless(tmp_path, capsys, monkeypatch):
    from model.config_io import CONFIG_DIR

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    data = yaml.safe_load((CONFIG_DIR / "scenarios" / "scripted_free.yaml").read_text())
    data["duration"] = 0.3
    del data["replace_path"]  # at 0.6 s: after this run's end
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "run"
    args = ["--scenario", str(scenario), "--out", str(out), "--quiet", "--viewer", "--no-video"]
    assert run_controller(args) == 0
    err = capsys.readouterr().err
    assert "no display" in err and "without the viewer" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["control"]["steps"] == 300 and s["control"]["mode"] == "lockstep"  # as without
