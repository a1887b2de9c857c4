"""`geoskill train --seeds`: several seeds trained, each judged on demonstrations its fold models
did not see, the best kept and every seed's figures recorded; locally and through Ray alike."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from app.model_cli import train_main
from app.seed_selection import (
    demo_folds,
    parse_seeds,
    score,
    select,
    selection_jobs,
    spread,
    subset,
    summarise,
)
from model.checkpoint import load_checkpoint
from model.dataset import load_dataset, save_dataset
from model.skill_config import load_skill
from model.toy_data import toy_jc_dataset
from model.training import train

EPOCHS = 3


@pytest.fixture(scope="module")
def toy_npz(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "toy.npz"
    save_dataset(path, toy_jc_dataset(seed=3, n_demos=4, n_points=40))
    return path


@pytest.fixture(scope="module")
def chosen(toy_npz, tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "toy.pt"
    argv = ["--data", str(toy_npz), "--out", str(out), "--epochs", str(EPOCHS), "--seeds", "0-1",
            "--folds", "2", "--candidates", str(out.parent / "every"), "--quiet"]  # fmt: skip
    assert train_main(argv) == 0
    return out


def test_seeds_and_folds_are_read_as_written():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0-2,9") == [0, 1, 2, 9]
    for bad in ("", "a", "3-1", "1,1", "-2"):
        with pytest.raises(ValueError):
            parse_seeds(bad)
    assert demo_folds(4) == [[0], [1], [2], [3]]  # leave one demo out
    assert demo_folds(5, 2) == [[0, 2, 4], [1, 3]]
    for bad in (1, 6):
        with pytest.raises(ValueError):
            demo_folds(5, bad)


def test_a_fold_model_never_sees_its_held_out_demos(toy_npz):
    ds = load_dataset(toy_npz)
    ids = np.unique(ds.demo)
    train_part, held = subset(ds, [1, 3], keep=False), subset(ds, [1, 3], keep=True)
    assert set(np.unique(train_part.demo)) == {ids[0], ids[2]}
    assert set(np.unique(held.demo)) == {ids[1], ids[3]}
    assert len(train_part.position) + len(held.position) == len(ds.position)
    jobs = selection_jobs([0, 1], demo_folds(4))
    assert len(jobs) == 2 * (4 + 1)
    assert all(set(j.held_out) == {j.fold} for j in jobs if j.fold is not None)


def test_the_kept_model_is_the_best_seeds_full_model_and_every_seed_is_recorded(chosen, toy_npz):
    model, skill, report = load_checkpoint(chosen)
    sel = report["selection"]
    assert sel["folds"] == 2 and set(sel["seeds"]) == {"0", "1"}
    scores = {int(s): t["score"] for s, t in sel["seeds"].items()}
    assert sel["chosen_seed"] == min(scores, key=scores.get) == report["seed"]
    for t in sel["seeds"].values():
        assert all(np.isfinite(t[k]) and t[k] > 0 for k in ("recon_pos", "dtw_pos", "dtw_rad",
                                                             "own_worst_dtw_pos"))  # fmt: skip
    # the shipped model is the chosen seed trained on every demo, as `--seed` would train it
    ds = load_dataset(toy_npz)
    alone, _ = train(ds, skill, EPOCHS, report["seed"], progress=False)
    for k, v in alone.state_dict().items():
        assert torch.equal(v, model.state_dict()[k]), k
    # and every seed's model is kept beside it, with the same selection in its report
    for seed in (0, 1):
        m, _, r = load_checkpoint(chosen.parent / "every" / f"toy_jc_seed{seed}.pt")
        assert r["seed"] == seed and r["selection"] == sel
        same = all(torch.equal(v, m.state_dict()[k]) for k, v in model.state_dict().items())
        assert same == (seed == report["seed"])


def test_the_same_choice_through_a_local_ray_cluster(chosen, toy_npz):
    _, _, report = load_checkpoint(chosen)
    ds = load_dataset(toy_npz)
    skill = load_skill("toy_jc")
    _, again, _ = select(ds, skill, [0, 1], demo_folds(4, 2), EPOCHS, ray_address="local",
                         progress=False)  # fmt: skip
    assert again["selection"] == report["selection"]


def test_the_score_weighs_length_by_the_spread_and_turn_in_radians(toy_npz):
    ds = load_dataset(toy_npz)
    size = spread(ds)
    fig = {"recon_pos": 0.1 * size, "recon_rad": 0.2, "dtw_pos": 0.3 * size, "dtw_rad": 0.4}
    assert score([fig], size) == pytest.approx(0.4 + 0.6)
    worse = [{**fig, "demo": 0}, {**fig, "demo": 1, "dtw_rad": 1.4}]
    better = [{**fig, "demo": 0}, {**fig, "demo": 1}]
    results = [{"job": j, "figures": f} for j, f in
               zip(selection_jobs([5, 6], [[0, 1]])[2:], [worse, better], strict=True)]
    assert summarise(results, ds, [[0, 1]])[0] == 6


def test_bad_selection_arguments_are_one_line_and_exit_2(toy_npz, tmp_path, capsys):
    out = tmp_path / "m.pt"
    base = ["--data", str(toy_npz), "--out", str(out), "--epochs", "1", "--quiet"]
    cases = [(["--seeds", "4-2"], "--seeds"), (["--seeds", "0-1", "--folds", "9"], "--folds"),
             (["--folds", "2"], "go with --seeds"),
             (["--seeds", "0", "--workers", "0"], "--workers"),
             (["--candidates", str(tmp_path)], "go with --seeds"),
             (["--seeds", "0", "--candidates", str(toy_npz)], "--candidates")]
    for extra, needle in cases:
        assert train_main(base + extra) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and needle in err, err
        assert not out.exists()
    with pytest.raises(SystemExit):  # argparse: --seed and --seeds exclude each other
        train_main(base + ["--seed", "1", "--seeds", "0-1"])
