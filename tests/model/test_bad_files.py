"""Property-based: corrupted datasets (`geoskill train --data`) and checkpoints (`geoskill plot
--model`) get exit code 2, one line naming the file and the reason, and no output file."""

from __future__ import annotations

import io
from functools import cache

import numpy as np
import pytest
import torch
from hypothesis import strategies as st

from app.cli import geoskill
from app.model_cli import PRETRAINED_DIR
from model.checkpoint import FORMAT_VERSION
from tests.bad_input import assert_rejected, call, run_examples

TOY = PRETRAINED_DIR / "toy_jc"
pytestmark = pytest.mark.filterwarnings("ignore:Generating overly large repr")  # file bytes


@cache
def _arrays() -> dict[str, np.ndarray]:
    with np.load(TOY.with_suffix(".npz")) as f:
        return {k: f[k] for k in f.files}


@cache
def _payload_bytes() -> bytes:
    return TOY.with_suffix(".pt").read_bytes()


@pytest.fixture
def stubbed(monkeypatch):
    def accepted(*args, **kwargs):
        raise AssertionError("the bad file was accepted")

    monkeypatch.setattr("model.training.train", accepted)
    monkeypatch.setattr("model.plots.plot_latent", accepted)


def _npz(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _bad_datasets() -> st.SearchStrategy[tuple[bytes, str]]:
    """(file bytes, what the message must name)."""
    a = _arrays()
    n = len(a["demo"])

    def changed(key: str, value: np.ndarray | None) -> dict[str, np.ndarray]:
        out = dict(a)
        if value is None:
            del out[key]
        else:
            out[key] = value
        return out

    row = st.integers(0, n - 1)
    key = st.sampled_from(["position", "orientation", "time"])

    def nan_at(k: str, i: int, v: float) -> tuple[bytes, str]:
        x = a[k].astype(float).copy()
        x.reshape(n, -1)[i, 0] = v
        return _npz(changed(k, x)), k

    def scaled(i: int, s: float) -> tuple[bytes, str]:
        q = a["orientation"].copy()
        q[i] *= s
        return _npz(changed("orientation", q)), "not unit length"

    def reshaped(k: str, how: int) -> tuple[bytes, str]:
        x = a[k]
        x = [x[:-1], x[..., None], x[None]][how]
        return _npz(changed(k, x)), k

    return st.one_of(
        st.sampled_from(["position", "orientation", "demo", "time"]).map(
            lambda k: (_npz(changed(k, None)), k)
        ),
        st.tuples(key, row, st.sampled_from([np.nan, np.inf, -np.inf])).map(lambda t: nan_at(*t)),
        st.tuples(row, st.one_of(st.floats(0, 0.99), st.floats(1.01, 100))).map(
            lambda t: scaled(*t)
        ),
        st.tuples(st.sampled_from(["position", "orientation", "time"]), st.integers(0, 2)).map(
            lambda t: reshaped(*t)
        ),
        st.floats(0.01, 0.99).map(lambda f: (_npz(changed("demo", a["demo"] + f)), "demo")),
        st.sampled_from(["demo", "group"]).map(
            lambda k: (_npz(changed(k, np.stack([a["demo"]] * 2, 1))), k)
        ),
        st.sampled_from(["U", "c", "?"]).map(
            lambda t: (_npz(changed("position", a["position"].astype(t))), "position")
        ),
        st.integers(0, len(_npz(a)) - 1).map(lambda k: (_npz(a)[:k], "")),
        st.binary(max_size=64).map(lambda b: (b, "")),
    )


def test_corrupted_datasets(stubbed, tmp_path):
    out = tmp_path / "model.pt"

    def check(case: tuple[bytes, str]) -> None:
        data, needle = case
        f = tmp_path / "bad.npz"
        f.write_bytes(data)
        o = call(geoskill, ["train", "--data", str(f), "--out", str(out), "--quiet"])
        assert_rejected(o, "geoskill train", str(f), needle)
        assert not out.exists() and not list(tmp_path.glob(".*")), "output left behind"

    assert run_examples(_bad_datasets(), check, 100) >= 100


def _bad_checkpoints() -> st.SearchStrategy[tuple[bytes, str]]:
    """(file bytes, what the message must say): truncated, foreign, another format version,
    damaged contents."""
    raw = _payload_bytes()

    def saved(change) -> bytes:
        data = torch.load(io.BytesIO(raw), weights_only=True)
        change(data)
        buf = io.BytesIO()
        torch.save(data, buf)
        return buf.getvalue()

    def nan_in(name: str) -> bytes:
        return saved(lambda d: d["state_dict"][name].view(-1).__setitem__(0, float("nan")))

    names = [k for k, v in torch.load(io.BytesIO(raw), weights_only=True)["state_dict"].items()
             if v.is_floating_point() and v.numel()]  # fmt: skip
    keys = ["format", "format_version", "arch", "state_dict", "skill_config", "report"]
    versions = st.one_of(st.integers(-5, 100).filter(lambda v: v != FORMAT_VERSION),
                         st.text(max_size=3))  # fmt: skip
    others = st.one_of(st.integers(), st.lists(st.integers(), max_size=2), st.text(max_size=4))
    return st.one_of(
        st.integers(0, len(raw) - 1).map(lambda k: (raw[:k], "checkpoint")),
        st.binary(max_size=64).map(lambda b: (b, "")),
        st.just((_npz(_arrays()), "not a geoskill checkpoint")),
        versions.map(lambda v: (saved(lambda d: d.update(format_version=v)), "format_version")),
        st.sampled_from(keys).map(lambda k: (saved(lambda d: d.pop(k)), "checkpoint")),
        st.tuples(st.sampled_from(["arch", "state_dict", "skill_config", "report"]), others).map(
            lambda t: (saved(lambda d: d.update({t[0]: t[1]})), t[0])
        ),
        st.sampled_from(names).map(lambda k: (nan_in(k), "not finite")),
        st.sampled_from(names).map(
            lambda k: (saved(lambda d: d["state_dict"].update({k: torch.zeros(3, 1)})), "damaged")
        ),
    )


def test_corrupted_checkpoints(stubbed, tmp_path):
    out = tmp_path / "fig.png"

    def check(case: tuple[bytes, str]) -> None:
        data, needle = case
        f = tmp_path / "bad.pt"
        f.write_bytes(data)
        o = call(geoskill, ["plot", "--model", str(f), "--out", str(out)])
        assert_rejected(o, "geoskill plot", str(f), needle)
        assert not out.exists() and not list(tmp_path.glob(".*")), "output left behind"

    assert run_examples(_bad_checkpoints(), check, 100) >= 100
