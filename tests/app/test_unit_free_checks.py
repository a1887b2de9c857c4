"""A pose is judged against a skill in the skill's own terms (model.manifold_tolerance): toy
demonstrations 20 times their size (18 units across, like the letter data published with the
paper, read as metres) plan between their own ends as the toy does, and poses far off either are
refused; data written in centimetres plans as the same data in metres (to 1e-9 m)."""

from __future__ import annotations

import numpy as np
import pytest

from app.geodesic_cli import geodesic_main
from app.model_cli import train_main
from model.dataset import load_dataset, save_dataset
from model.toy_data import toy_jc_dataset

SCALES = {"m": 1.0, "big": 20.0}


@pytest.fixture(scope="module")
def skills(tmp_path_factory):
    """name -> (dataset, checkpoint): the toy in metres, 20x larger, and in centimetres."""
    root = tmp_path_factory.mktemp("units")
    base = toy_jc_dataset(seed=1, n_demos=4, n_points=60)
    out = {}
    for name, scale in (*SCALES.items(), ("cm", 1.0)):
        data = root / f"{name}.npz"
        if name == "cm":  # the same numbers as the metres' file, written in centimetres
            np.savez(data, position=100.0 * base.position, orientation=base.orientation,
                     demo=base.demo, time=base.time, position_unit=np.array("cm"))  # fmt: skip
        else:
            save_dataset(data, base.__class__(scale * base.position, base.orientation, base.demo,
                                              base.time))  # fmt: skip
        model = root / f"{name}.pt"
        assert train_main(["--data", str(data), "--out", str(model), "--epochs", "60",
                           "--seed", "0", "--quiet"]) == 0  # fmt: skip
        out[name] = (load_dataset(data), model)
    return out


def _plan(model, start, goal, out, capsys) -> tuple[int, str]:
    fmt = lambda v: ",".join(f"{x:.17g}" for x in v)  # noqa: E731
    code = geodesic_main(["--model", str(model), "--start", fmt(start), "--goal", fmt(goal),
                          "--out", str(out)])  # fmt: skip
    return code, capsys.readouterr().err


@pytest.mark.parametrize("name", list(SCALES))
def test_a_demo_plans_between_its_own_ends_at_any_size(skills, name, tmp_path, capsys):
    ds, model = skills[name]
    extent = float(np.ptp(ds.position, axis=0).max())
    far_off = 0
    for rows in ds.demo_slices():
        start = np.r_[ds.position[rows[0]], ds.orientation[rows[0]]]
        goal = np.r_[ds.position[rows[-1]], ds.orientation[rows[-1]]]
        code, err = _plan(model, start, goal, tmp_path / "g.npz", capsys)
        assert code == 0 and "off the learned manifold" not in err, err
        path = np.load(tmp_path / "g.npz")["position"]
        gap = np.linalg.norm(path[:, None] - ds.position[None], axis=2).min(axis=1)
        assert gap.max() < 0.05 * extent  # the geodesic keeps to the data, whatever its size
        moved = start.copy()
        moved[:2] += 2.0 * extent  # two extents off the data
        code, err = _plan(model, moved, goal, tmp_path / "f.npz", capsys)
        far_off += code == 2 and "far off the skill's learned manifold" in err
        assert not (tmp_path / "f.npz").exists()
    assert far_off == len(ds.demo_slices())


def test_centimetres_plan_exactly_as_metres(skills, tmp_path, capsys):
    (m, m_model), (cm, cm_model) = skills["m"], skills["cm"]
    np.testing.assert_allclose(cm.position, m.position, rtol=1e-15, atol=0)
    rows = m.demo_slices()[1]
    start = np.r_[m.position[rows[0]], m.orientation[rows[0]]]
    goal = np.r_[m.position[rows[-1]], m.orientation[rows[-1]]]
    paths = []
    for model, out in ((m_model, tmp_path / "m.npz"), (cm_model, tmp_path / "cm.npz")):
        assert _plan(model, start, goal, out, capsys)[0] == 0
        paths.append(np.load(out)["position"])
    np.testing.assert_allclose(paths[1], paths[0], atol=1e-9)
