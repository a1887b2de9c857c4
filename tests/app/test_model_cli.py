"""`geoskill train` and `geoskill plot`: a short real run of each, and bad input that gets one
line naming the argument or file, exit code 2 and no output file."""

from __future__ import annotations

import numpy as np
import pytest

from app.model_cli import plot_main, train_main
from model.checkpoint import load_checkpoint
from model.dataset import save_dataset
from model.toy_data import toy_jc_dataset


@pytest.fixture(scope="module")
def toy_npz(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "toy.npz"
    save_dataset(path, toy_jc_dataset(seed=1, n_demos=3, n_points=40))
    return path


@pytest.fixture(scope="module")
def toy_pt(toy_npz, tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "toy.pt"
    argv = ["--data", str(toy_npz), "--out", str(out), "--epochs", "3", "--seed", "2", "--quiet"]
    assert train_main(argv) == 0
    return out


def _bad(main, argv, capsys, *needles: str) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err


def test_train_writes_a_checkpoint_and_prints_its_figures(toy_pt, capsys):
    model, skill, report = load_checkpoint(toy_pt)
    assert skill.name == "toy_jc" and (model.position_dim, model.orientation_dim) == (2, 3)
    assert report["epochs"] == 3 and report["seed"] == 2 and report["n_rows"] == 120
    assert not list(toy_pt.parent.glob(".*"))  # no temporary file left


def test_train_bad_input(tmp_path, toy_npz, capsys):
    out = tmp_path / "m.pt"
    _bad(train_main, ["--skill", "no_such_skill", "--out", str(out)], capsys, "no_such_skill.yaml")
    _bad(train_main, ["--data", str(tmp_path / "none.npz"), "--out", str(out)], capsys, "none.npz")
    text = tmp_path / "text.npz"
    text.write_text("not a dataset")
    _bad(train_main, ["--data", str(text), "--out", str(out)], capsys, "text.npz")
    _bad(train_main, ["--data", str(toy_npz), "--out", str(tmp_path / "m.txt")], capsys, "--out")
    _bad(
        train_main, ["--data", str(toy_npz), "--out", str(out), "--epochs", "0"], capsys, "--epochs"
    )
    _bad(
        train_main,
        ["--data", str(toy_npz), "--skill-config", "grasp", "--out", str(out), "--epochs", "1"],
        capsys,
        "toy.npz",
        "P=2, Q=3",
    )
    _bad(train_main, ["--out", str(out)], capsys, "--skill", "--data")  # neither given
    _bad(train_main, ["--skill", "grasp", "--out", str(out), "--seed", "x"], capsys, "--seed")
    assert not list(tmp_path.glob("*.pt")) and not list(tmp_path.glob(".*"))


def test_plot_writes_the_figure(toy_pt, toy_npz, tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert plot_main(["--model", str(toy_pt), "--out", str(out), "--data", str(toy_npz)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert str(out) in capsys.readouterr().out
    assert not list(tmp_path.glob(".*"))


def test_plot_bad_input(toy_pt, tmp_path, capsys):
    out = tmp_path / "fig.png"
    _bad(plot_main, ["--model", str(tmp_path / "none.pt"), "--out", str(out)], capsys, "none.pt")
    cut = tmp_path / "cut.pt"
    cut.write_bytes(toy_pt.read_bytes()[:1000])
    _bad(plot_main, ["--model", str(cut), "--out", str(out)], capsys, "cut.pt")
    _bad(plot_main, ["--model", str(toy_pt), "--out", str(tmp_path / "fig.pdf")], capsys, "--out")
    grasp = tmp_path / "grasp.npz"
    rng = np.random.default_rng(0)
    q = rng.normal(size=(10, 4))
    from model.dataset import DemoDataset

    ds = DemoDataset(
        position=rng.normal(size=(10, 3)),
        orientation=q / np.linalg.norm(q, axis=1, keepdims=True),
        demo=np.zeros(10, dtype=np.int64),
        time=np.arange(10) * 0.01,
    )
    save_dataset(grasp, ds)
    _bad(
        plot_main,
        ["--model", str(toy_pt), "--out", str(out), "--data", str(grasp)],
        capsys,
        "grasp.npz",
        "P=3, Q=4",
    )
    assert not out.exists() and not list(tmp_path.glob(".*"))
