"""A dataset carries its position unit: a file in millimetres loads as the same data in metres,
saved data says metres, and a unit it cannot convert is refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from model.dataset import DatasetError, load_dataset, save_dataset
from model.toy_data import toy_jc_dataset


def _write(path, ds, unit) -> None:
    metres = {"m": 1.0, "cm": 0.01, "mm": 0.001}.get(unit, 1.0) if isinstance(unit, str) else 1.0
    np.savez(path, position=ds.position / metres,
             orientation=ds.orientation, demo=ds.demo, time=ds.time,
             position_unit=np.asarray(unit))  # fmt: skip


@pytest.mark.parametrize("unit", ["m", "cm", "mm"])
def test_positions_load_in_metres_whatever_the_unit(tmp_path, unit):
    ds = toy_jc_dataset(seed=2, n_demos=2, n_points=30)
    _write(tmp_path / "d.npz", ds, unit)
    np.testing.assert_allclose(load_dataset(tmp_path / "d.npz").position, ds.position,
                               rtol=1e-15, atol=0)  # fmt: skip


def test_saved_data_says_metres_and_reads_back_bit_for_bit(tmp_path):
    ds = toy_jc_dataset(seed=2, n_demos=2, n_points=30)
    save_dataset(tmp_path / "d.npz", ds)
    assert str(np.load(tmp_path / "d.npz")["position_unit"]) == "m"
    assert np.array_equal(load_dataset(tmp_path / "d.npz").position, ds.position)


@pytest.mark.parametrize("unit", ["inch", "", np.arange(3)])
def test_a_unit_it_cannot_convert_is_refused(tmp_path, unit):
    ds = toy_jc_dataset(seed=2, n_demos=2, n_points=30)
    _write(tmp_path / "d.npz", ds, unit)
    with pytest.raises(DatasetError) as exc:
        load_dataset(tmp_path / "d.npz")
    msg = str(exc.value)
    assert "d.npz: position_unit:" in msg and "is not one of m, cm, mm" in msg and "\n" not in msg
