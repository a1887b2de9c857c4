"""Property-based: malformed pose strings for `geoskill geodesic --start/--goal` and goals far
off the learned manifold get exit code 2, one line naming the argument, no output file; a
geodesic scenario whose goal is far off the manifold is refused before it runs."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import yaml
from hypothesis import strategies as st

from app.cli import geoskill, run_controller
from app.model_cli import PRETRAINED_DIR
from app.pose_checks import REACH, SHOULDER
from model.checkpoint import load_checkpoint
from model.config_io import CONFIG_DIR
from model.dataset import load_dataset
from tests.bad_input import assert_rejected, call, dump, run_examples

MODEL = PRETRAINED_DIR / "grasp.pt"


@cache
def _grasp():
    return load_checkpoint(MODEL)


@cache
def _grasp_data():
    return load_dataset(PRETRAINED_DIR / "grasp.npz")


def _fmt(v) -> str:
    return ",".join(repr(float(x)) for x in v)


@pytest.fixture
def stubbed(monkeypatch):
    """The checkpoint read once; building the planner's graph means the input was accepted."""

    def accepted(*args, **kwargs):
        raise AssertionError("the bad input was accepted: the planner's graph was built")

    monkeypatch.setattr("model.checkpoint.load_checkpoint", lambda path: _grasp())
    monkeypatch.setattr("planner.latent_graph.LatentGraph", accepted)


def _good() -> tuple[str, str]:
    ds = _grasp_data()
    rows = ds.demo_slices()[0]
    pose = lambda i: np.r_[ds.position[i], ds.orientation[i]]  # noqa: E731
    return _fmt(pose(rows[0])), _fmt(pose(rows[-1]))


def _not_a_number() -> st.SearchStrategy[str]:
    """Tokens that are no decimal number (float() refuses them, or they are forms it takes that
    the CLI does not: digit separators, non-ASCII digits, nothing at all)."""

    def refused(s: str) -> bool:
        try:
            float(s)
        except ValueError:
            return "," not in s
        return False

    return st.one_of(
        st.text(min_size=1, max_size=6).filter(refused),
        st.sampled_from(["", " ", "1_0", "\u0661", "0x1", "1e", "--1", "1..2", "(1", "[0]"]),
    )


def _malformed_pose() -> st.SearchStrategy[tuple[str, str]]:
    """(pose string, what the message must say) for a grasp pose of 7 numbers."""
    num = st.floats(-1, 1, allow_nan=False).map(repr)
    wrong_count = st.lists(num, max_size=12).filter(lambda v: len(v) != 7)
    bad_token = st.tuples(st.lists(num, min_size=7, max_size=7), st.integers(0, 6),
                          _not_a_number())  # fmt: skip
    non_finite = st.tuples(st.lists(num, min_size=7, max_size=7), st.integers(0, 6),
                           st.sampled_from(["nan", "inf", "-inf", "1e999", "NaN"]))  # fmt: skip
    quat = st.tuples(*[st.floats(-3, 3)] * 4).filter(lambda q: abs(np.linalg.norm(q) - 1) > 0.01)
    direction = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)
    far = st.tuples(direction, st.floats(REACH + 0.01, 50)).map(
        lambda a: SHOULDER + a[1] * np.array(a[0]) / np.linalg.norm(a[0])
    )

    def put(a):
        values, i, token = a
        values[i] = token
        return values

    return st.one_of(
        wrong_count.map(lambda v: (",".join(v), "values")),
        bad_token.map(lambda a: (",".join(put(a)), "comma-separated numbers")),
        non_finite.map(lambda a: (",".join(put(a)), "finite")),
        quat.map(lambda q: (_fmt([0.4, -0.2, 0.3, *q]), "unit length")),
        far.map(lambda p: (_fmt([*p, 1.0, 0.0, 0.0, 0.0]), "workspace")),
        st.sampled_from([";", " ", "|", ", ,"]).map(
            lambda sep: (sep.join(["0.4", "-0.2", "0.3", "1", "0", "0", "0"]), "numbers")
        ),
    )


def _far_off_manifold() -> st.SearchStrategy[np.ndarray]:
    """Grasp poses inside the workspace but far from every demonstration: the hand 25 cm or more
    from every recorded position, or turned 90 degrees or more from every recorded orientation."""
    ds = _grasp_data()
    position = st.tuples(st.floats(-0.6, 0.8), st.floats(-0.7, 0.7), st.floats(0.05, 0.9)).map(
        np.array
    )
    far = position.filter(
        lambda p: (
            np.linalg.norm(p - SHOULDER) < REACH - 0.05
            and np.min(np.linalg.norm(ds.position - p, axis=1)) > 0.25
        )
    )
    quat = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)
    turned = st.tuples(st.integers(0, len(ds.demo) - 1), quat).map(
        lambda a: np.r_[ds.position[a[0]], np.array(a[1]) / np.linalg.norm(a[1])]
    )
    turned = turned.filter(  # 90 degrees or more: |<q, q_k>| <= cos 45
        lambda p: np.max(np.abs(ds.orientation @ p[3:])) < np.cos(np.radians(45))
    )
    return st.one_of(far.map(lambda p: np.r_[p, _grasp_data().orientation[0]]), turned)


def test_malformed_pose_strings(stubbed, tmp_path):
    start, goal = _good()
    out = tmp_path / "path.npz"

    def check(case) -> None:
        (text, reason), which = case
        args = {"--start": start, "--goal": goal, which: text}
        argv = ["geodesic", "--model", str(MODEL), *(x for kv in args.items() for x in kv)]
        o = call(geoskill, [*argv, "--out", str(out)])
        assert_rejected(o, "geoskill geodesic", which, reason)
        assert not list(tmp_path.iterdir()), "output left behind"

    cases = st.tuples(_malformed_pose(), st.sampled_from(["--start", "--goal", "--via"]))
    assert run_examples(cases, check, 150) >= 150


def test_goal_far_off_the_manifold(stubbed, tmp_path):
    start, _ = _good()
    out = tmp_path / "path.npz"

    def check(goal: np.ndarray) -> None:
        argv = ["geodesic", "--model", str(MODEL), "--start", start, "--goal", _fmt(goal)]
        o = call(geoskill, [*argv, "--out", str(out)])
        assert_rejected(o, "geoskill geodesic", "--goal", "far off the skill's learned manifold")
        assert not list(tmp_path.iterdir()), "output left behind"

    assert run_examples(_far_off_manifold(), check, 40) >= 40


def test_scenario_goal_far_off_the_manifold(monkeypatch, tmp_path):
    """The real run_scenario, up to the planner's warm-up (reached only once the check passed)."""

    def accepted(*args, **kwargs):
        raise AssertionError("the goal was accepted: the planner was warmed up")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("app.geodesic_setup.warm_up", accepted)
    monkeypatch.setattr("app.geodesic_setup.load_checkpoint", lambda path: _grasp())
    monkeypatch.setattr("app.geodesic_setup.load_dataset", lambda path: _grasp_data())
    base = yaml.safe_load((CONFIG_DIR / "scenarios" / "grasp_free.yaml").read_text())

    def check(goal: np.ndarray) -> None:
        base["path"]["goal"] = {"pose": [float(v) for v in goal]}
        f = tmp_path / "far_goal.yaml"
        f.write_text(dump(base))
        o = call(run_controller, ["--scenario", str(f), "--quiet", "--no-video"])
        line = assert_rejected(o, "run-controller", str(f), "path.goal", "far off")
        assert "far off the skill's learned manifold" in line
        assert not (tmp_path / "runs").exists(), "a run folder was left behind"

    assert run_examples(_far_off_manifold(), check, 15) >= 15
