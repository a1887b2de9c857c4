"""Property-based: malformed scenario and robot YAML given to `run-controller` (in-process) gets
exit code 2, one line naming the file and the key, no traceback and no run folder. A run that
got past the checks would reach `run_scenario`, which the tests replace by a failure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import strategies as st

from app.cli import run_controller
from app.pose_checks import REACH, SHOULDER
from model.config_io import CONFIG_DIR
from tests.bad_input import (
    Mutation,
    dump,
    mutated_file_check,
    run_examples,
    yaml_mutations,
)

SCENARIOS = ("grasp_static_obstacle", "scripted_free", "scripted_crossing_obstacle")
SCENARIO_REQUIRED = [
    ("name",),
    ("duration",),
    ("safety_margin",),
    ("path",),
    ("path", "type"),
    ("skill",),
    ("path", "start"),
    ("path", "goal"),
    ("path", "poses"),
    ("start",),
    ("replace_path", "at"),
    ("replace_path", "poses"),
    ("obstacles", 0, "radius"),
    ("obstacles", 0, "motion"),
    ("obstacles", 0, "motion", "type"),
    ("obstacles", 0, "motion", "position"),
    ("obstacles", 0, "motion", "start"),
    ("obstacles", 0, "motion", "t_end"),
]
SCENARIO_POSITIVE = [
    ("duration",),
    ("obstacles", 0, "radius"),
    ("max_linear_velocity",),
    ("replace_path", "at"),
    ("obstacles", 0, "motion", "t_end"),
]
ROBOT_REQUIRED = [
    ("joint_names",),
    ("position_min",),
    ("position_max",),
    ("velocity_limit",),
    ("torque_limit",),
    ("capsules",),
    ("capsules", 0, "link"),
    ("capsules", 3, "a"),
    ("capsules", 5, "radius"),
]
ROBOT_POSITIVE = [
    *(("velocity_limit", i) for i in range(7)),
    *(("torque_limit", i) for i in range(7)),
    ("torque_rate_limit",),
    ("control_period",),
    ("capsules", 0, "radius"),
    ("capsules", 4, "radius"),
    ("impedance", "stiffness_translation"),
    ("impedance", "damping_ratio"),
    ("timing", "max_linear_velocity"),
    ("timing", "max_jerk"),
    ("qp", "eps_abs"),
    ("qp", "max_iter"),
    ("qp", "influence_distance"),
    ("qp", "barrier_k1"),
    ("qp", "velocity_margin"),
]


def _text(path: Path) -> str:
    return path.read_text()


@pytest.fixture
def no_runs(monkeypatch, tmp_path):
    """Work in tmp_path (run folders go to ./runs) with run_scenario replaced by a failure."""

    def accepted(*args, **kwargs):
        raise AssertionError("the bad input was accepted: run_scenario was reached")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("app.run_scenario.run_scenario", accepted)
    return tmp_path


def _no_run_output(folder: Path) -> None:
    assert not (folder / "runs").exists(), "a run folder was left behind"
    assert not [p for p in folder.iterdir() if p.suffix != ".yaml"], "output left behind"


def _check(folder: Path, argv_of, needle_of=lambda m: m.needle):
    """The oracle for one mutated file given to run-controller, written under `folder`."""
    return mutated_file_check(
        folder, run_controller, "run-controller", argv_of, _no_run_output, needle_of
    )


def test_malformed_scenario_yaml(no_runs):
    strategies = [
        yaml_mutations(
            _text(CONFIG_DIR / "scenarios" / f"{s}.yaml"), SCENARIO_REQUIRED, SCENARIO_POSITIVE
        ).map(lambda m, s=s: (s, m))
        for s in SCENARIOS
    ]
    check = _check(no_runs, lambda f: ["--scenario", str(f), "--quiet", "--no-video"])
    assert run_examples(st.one_of(strategies), check, 200) >= 200


def test_malformed_robot_yaml(no_runs):
    text = _text(CONFIG_DIR / "robots" / "panda.yaml")
    strategy = yaml_mutations(text, ROBOT_REQUIRED, ROBOT_POSITIVE).map(lambda m: ("robot", m))
    check = _check(no_runs, lambda f: ["--robot", str(f), "--scenario", "scripted_free", "--quiet"])
    assert run_examples(strategy, check, 100) >= 100


# ---- valid YAML, but not for this robot ---------------------------------------------------


def _robot_misfits() -> st.SearchStrategy[Mutation]:
    """robot.yaml with names the URDF does not have, limits the wrong way round, or a table
    barrier below the simulated table's top."""
    data = yaml.safe_load(_text(CONFIG_DIR / "robots" / "panda.yaml"))
    name = st.from_regex(r"[a-z][a-z0-9_]{0,10}", fullmatch=True).map(lambda s: f"x_{s}")

    def renamed(key: str, i: int | None, new: str) -> Mutation:
        d = yaml.safe_load(dump(data))
        if key == "joint_names":
            d[key][i] = new
        elif key == "capsules":
            d[key][i]["link"] = new
        else:
            d[key] = new
        return Mutation(dump(d), key, f"{key}[{i}] = {new}")

    def swapped(i: int) -> Mutation:
        d = yaml.safe_load(dump(data))
        d["position_min"][i], d["position_max"][i] = d["position_max"][i], d["position_min"][i]
        return Mutation(dump(d), "position_min", f"limits of joint {i} swapped")

    def lowered(height: float) -> Mutation:
        d = yaml.safe_load(dump(data))
        d["qp"]["table_height"] = height
        return Mutation(dump(d), "qp.table_height", f"table barrier at {height} m")

    n_caps = len(data["capsules"])
    return st.one_of(
        st.tuples(st.integers(0, 6), name).map(lambda a: renamed("joint_names", *a)),
        st.tuples(st.integers(0, n_caps - 1), name).map(lambda a: renamed("capsules", *a)),
        name.map(lambda s: renamed("tcp_frame", None, s)),
        st.lists(name, min_size=1, max_size=2).map(lambda s: renamed("finger_joints", None, s)),
        st.integers(0, 6).map(swapped),
        st.floats(-5.0, -1e-6).map(lowered),
    )


def test_robot_yaml_that_does_not_fit_the_urdf(no_runs):
    check = _check(no_runs, lambda f: ["--robot", str(f), "--scenario", "scripted_free", "--quiet"])
    assert run_examples(_robot_misfits().map(lambda m: ("robot", m)), check, 40) >= 40


def _far_position() -> st.SearchStrategy[np.ndarray]:
    """A position out of the arm's reach or below the table top."""
    direction = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)
    beyond = st.tuples(direction, st.floats(REACH + 0.01, 20)).map(
        lambda a: SHOULDER + a[1] * np.array(a[0]) / np.linalg.norm(a[0])
    )
    below = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-5, -1e-3)).map(
        np.array
    )
    return st.one_of(beyond, below)


def _unreachable_scenarios() -> st.SearchStrategy[tuple[str, Mutation]]:
    """Shipped scenarios with a start joint beyond its limit or a pose out of the workspace."""
    free = yaml.safe_load(_text(CONFIG_DIR / "scenarios" / "scripted_free.yaml"))
    grasp = yaml.safe_load(_text(CONFIG_DIR / "scenarios" / "grasp_free.yaml"))
    robot = yaml.safe_load(_text(CONFIG_DIR / "robots" / "panda.yaml"))

    def joint(i: int, over: float) -> tuple[str, Mutation]:
        d = yaml.safe_load(dump(free))
        lo, hi = robot["position_min"][i], robot["position_max"][i]
        d["start"]["joint"][i] = hi + over if over > 0 else lo + over
        return "free", Mutation(dump(d), f"start.joint[{i}]", f"joint {i} at {over} beyond")

    def pose(where: str, k: int, p: np.ndarray) -> tuple[str, Mutation]:
        d = yaml.safe_load(dump(free if where != "path.goal" else grasp))
        if where == "path.goal":
            d["path"]["goal"] = {"pose": [*map(float, p), 0.0, 1.0, 0.0, 0.0]}
            return "grasp", Mutation(dump(d), "path.goal.pose", f"goal at {p}")
        poses = d[where]["poses"]
        k %= len(poses)
        poses[k][:3] = [float(v) for v in p]
        return "free", Mutation(dump(d), f"{where}.poses[{k}]", f"{where}[{k}] at {p}")

    over = st.one_of(st.floats(1e-3, 10), st.floats(-10, -1e-3))
    return st.one_of(
        st.tuples(st.integers(0, 6), over).map(lambda a: joint(*a)),
        st.tuples(
            st.sampled_from(["path", "replace_path", "path.goal"]),
            st.integers(0, 9),
            _far_position(),
        ).map(lambda a: pose(*a)),
    )


def test_scenario_that_the_robot_cannot_reach(no_runs):
    check = _check(no_runs, lambda f: ["--scenario", str(f), "--quiet", "--no-video"])
    assert run_examples(_unreachable_scenarios(), check, 60) >= 60


def test_a_sphere_inside_the_margin_at_the_start_is_refused(tmp_path, capsys):
    """A sphere already within the safety margin of a link at t = 0 cannot be kept out: the run
    is refused with one line naming the obstacle and the link (exit 2), no run folder."""
    from app.model_cli import PRETRAINED_DIR
    from model.dataset import load_dataset

    ds = load_dataset(PRETRAINED_DIR / "grasp.npz")
    start = ds.position[ds.demo_slices()[0][0]]  # the TCP at demo 0's start
    sc = yaml.safe_load((CONFIG_DIR / "scenarios" / "grasp_free.yaml").read_text())
    far = {"radius": 0.03, "motion": {"type": "static", "position": [0.0, 0.6, 0.9]}}
    above = (start + [0.0, 0.0, 0.09]).tolist()
    near = {"radius": 0.04, "motion": {"type": "static", "position": above}}
    sc["obstacles"] = [far, near]
    file = tmp_path / "overlap.yaml"
    file.write_text(dump(sc))
    out = tmp_path / "run"
    assert run_controller(["--scenario", str(file), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(file) in err
    assert "obstacles[1]" in err and "inside the safety margin" in err
    assert "panda_" in err or "fingers" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "franka"], "--host: needed with --robot franka"),
        (["--robot", "fr3", "--host", "127.0.0.1"], "--host: only with --robot franka"),
        (["--robot", "franka", "--host", "127.0.0.2", "--yes", "--no-realtime-kernel"],
         "cannot connect to the robot"),
        (["--yes"], "--yes: only with --robot franka"),
        (["--no-realtime-kernel"], "--no-realtime-kernel: only with --robot franka"),
        (["--robot", "franka", "--host", "h", "--realtime"], "--realtime: not with --robot franka"),
        (["--obstacles-from", "127.0.0.1:5005"], "--obstacles-from: only with --realtime"),
        (["--obstacle-slots", "2"], "--obstacle-slots: only with --obstacles-from"),
        (["--realtime", "--obstacles-from", "127.0.0.1:70000"], "--obstacles-from: '127.0.0.1"),
        (["--realtime", "--obstacles-from", "localhost"], "is not HOST:PORT"),
        (["--realtime", "--obstacles-from", "10.255.255.1:5005"], "cannot listen"),
    ],
)
def test_franka_and_feed_flags_that_do_not_fit_are_refused_in_one_line(tmp_path, capsys, argv,
                                                                        needle):  # fmt: skip
    """No host, a host or a robot's flag for a simulated robot, nothing listening there, a
    simulation's flag on the Franka, a feed in lock-step or at an address that is not one: one
    line, no run folder."""
    out = tmp_path / "run"
    rc = run_controller(["--scenario", "scripted_free", "--out", str(out), "--quiet", *argv])
    err = capsys.readouterr().err.strip()
    assert rc in (1, 2) and needle in err and len(err.splitlines()) == 1, err
    assert not out.exists()
