"""`geoskill geodesic`: a real run writes the path file and the figure; bad input gets one line,
exit code 2 and no output."""

from __future__ import annotations

import numpy as np
import pytest

from app.geodesic_cli import geodesic_main
from app.model_cli import PRETRAINED_DIR
from model.dataset import load_dataset

MODEL = str(PRETRAINED_DIR / "grasp.pt")


@pytest.fixture(scope="module")
def poses() -> tuple[str, str]:
    ds = load_dataset(PRETRAINED_DIR / "grasp.npz")
    rows = ds.demo_slices()[0]
    fmt = lambda i: ",".join(f"{v:.6f}" for v in np.r_[ds.position[i], ds.orientation[i]])  # noqa: E731
    return fmt(rows[0]), fmt(rows[-1])


def test_writes_the_path_and_the_figure(poses, tmp_path, capsys):
    out, fig = tmp_path / "path.npz", tmp_path / "fig.png"
    argv = ["--model", MODEL, "--start", poses[0], "--goal", poses[1], "--samples", "50",
            "--refine", "5", "--obstacle", "0.4,0.1,0.3,0.05,20", "--out", str(out),
            "--plot", str(fig)]  # fmt: skip
    assert geodesic_main(argv) == 0
    with np.load(out) as f:
        assert f["position"].shape == (50, 3) and f["orientation"].shape == (50, 4)
        assert f["latent"].shape == (50, 2) and float(f["length"]) > 0
        np.testing.assert_allclose(np.linalg.norm(f["orientation"], axis=1), 1.0, atol=1e-12)
        start = np.array([float(v) for v in poses[0].split(",")])
        assert np.linalg.norm(f["position"][0] - start[:3]) < 0.02
    assert fig.read_bytes()[:4] == b"\x89PNG"
    assert "wrote" in capsys.readouterr().out
    assert not list(tmp_path.glob(".*"))


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"--start": "1,2,3"}, "--start: needs 7 values"),
        ({"--goal": "a,b,c,d,e,f,g"}, "--goal"),
        ({"--start": "0.3,0,0.3,2,0,0,0"}, "unit length"),
        ({"--obstacle": "0.4,0.1,0.3,-0.05,20"}, "radius must be positive"),
        ({"--obstacle": "0.4,0.1,0.3"}, "--obstacle: needs 5 values"),
        ({"--out": "path.txt"}, "--out"),
        ({"--grid": "3"}, "--grid"),
        ({"--refine": "-1"}, "--refine: must be between 0"),
        ({"--clearance": "-0.01"}, "--clearance"),
        ({"--model": "missing.pt"}, "missing.pt"),
    ],
)
def test_bad_input(poses, tmp_path, capsys, change, needle):
    args = {"--model": MODEL, "--start": poses[0], "--goal": poses[1],
            "--out": str(tmp_path / "path.npz")}  # fmt: skip
    for k, v in change.items():
        args[k] = str(tmp_path / v) if k in ("--out", "--model") else v
    argv = [x for kv in args.items() for x in kv]
    assert geodesic_main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())
