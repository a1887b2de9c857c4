"""CSV demonstrations: columns in any order and case, units converted to metres, the quaternion
order declared for numbered columns, and every bad file refused in one line naming the file, the
line and the column."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from model.csv_demos import read_csv_demos
from model.dataset import DatasetError, load_dataset
from tests.planner.conftest import PRETRAINED


@pytest.fixture(scope="module")
def grasp():
    ds = load_dataset(PRETRAINED / "grasp.npz")
    return ds, np.flatnonzero(ds.demo < 3)


def write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return path


def test_named_columns_in_any_order_and_millimetres(tmp_path, grasp):
    ds, rows = grasp
    header = ["QX", "time", "x", "Y", "z", "qw", "demo", "qy", "qz", "comment"]
    lines = [[*ds.orientation[k, 1:2], ds.time[k] + 7.0, *(1e3 * ds.position[k]),
              ds.orientation[k, 0], f"take-{ds.demo[k]}", *ds.orientation[k, 2:], "ok"]
             for k in rows]  # fmt: skip
    got = read_csv_demos(write_csv(tmp_path / "d.csv", header, lines), unit="mm")
    np.testing.assert_allclose(got.position, ds.position[rows], atol=1e-12)
    np.testing.assert_allclose(got.orientation, ds.orientation[rows], atol=1e-12)
    np.testing.assert_allclose(got.time, ds.time[rows], atol=1e-9)  # each demo from 0 s
    assert np.array_equal(got.demo, ds.demo[rows]) and got.group is None


def test_numbered_columns_with_the_xyzw_order_and_a_group(tmp_path):
    rng = np.random.default_rng(0)
    q = rng.normal(size=(6, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = rng.normal(size=(6, 2))
    rows = [[d, t, *p[k], *q[k, 1:], q[k, 0], g]
            for k, (d, t, g) in enumerate([(0, 0, 1), (0, 1, 1), (0, 2, 1), (5, 0, 2), (5, 1, 2),
                                           (5, 2, 2)])]  # fmt: skip
    f = write_csv(tmp_path / "d.csv", ["demo", "time", "p0", "p1", "q0", "q1", "q2", "q3",
                                       "group"], rows)  # fmt: skip
    got = read_csv_demos(f, unit="cm", quaternion_order="xyzw")
    np.testing.assert_allclose(got.position, 0.01 * p)
    np.testing.assert_allclose(got.orientation, q, atol=1e-15)
    assert got.demo.tolist() == [0, 0, 0, 1, 1, 1] and got.group.tolist() == [1, 1, 1, 2, 2, 2]
    # read as w first, the same numbers are other orientations
    assert not np.allclose(read_csv_demos(f).orientation, q)


GOOD = ["demo", "time", "x", "y", "z", "qw", "qx", "qy", "qz"]
ROW = [0, 0.0, 0.4, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0]


def _rows(*changes: tuple[int, int, object]) -> list[list]:
    rows = [list(ROW), [0, 0.1, *ROW[2:]], [0, 0.2, *ROW[2:]]]
    for i, j, v in changes:
        rows[i][j] = v
    return rows


@pytest.mark.parametrize(
    ("header", "rows", "needle"),
    [
        (GOOD[1:], [r[1:] for r in _rows()], "column 'demo' missing"),
        ([c for c in GOOD if c != "qz"], [r[:-1] for r in _rows()], "column 'qz' missing"),
        ([*GOOD, "p0", "p1"], [[*r, 1, 2] for r in _rows()], "both x,y,z and p0"),
        (GOOD, _rows((1, 3, "abc")), "line 3, column 'y': 'abc' is not a number"),
        (GOOD, _rows((2, 4, "nan")), "line 4, column 'z': 'nan' is not finite"),
        (GOOD, _rows((1, 5, 0.5)), "line 3: the quaternion has norm"),
        (GOOD, _rows((2, 1, 0.05)), "line 4: time goes backwards in demo '0'"),
        (GOOD, _rows((2, 0, 1)), "demo '1' has 1 pose"),
        (GOOD, [*_rows(), [0, 0.3, 0.4]], "line 5: 3 values, the header has 9"),
        ([*GOOD, "group"], [[*r, g] for r, g in zip(_rows(), [0, 0, 1], strict=True)],
         "rows of several groups"),
        ([*GOOD, "group"], [[*r, 0.5] for r in _rows()], "a whole number"),
        (["demo", "time", "x", "time"], [[0, 0, 0, 0]], "'time' appears twice"),
        (GOOD, [], "no poses"),
    ],
)
def test_bad_files_get_one_line_naming_the_file_and_where(tmp_path, header, rows, needle):
    f = write_csv(tmp_path / "bad.csv", header, rows)
    with pytest.raises(DatasetError) as exc:
        read_csv_demos(f)
    msg = str(exc.value)
    assert msg.startswith(str(f)) and needle in msg and "\n" not in msg, msg


def test_the_declared_order_must_fit_the_columns(tmp_path):
    f = write_csv(tmp_path / "d.csv", GOOD, _rows())
    for order, needle in (("xyzw", "name their order"), ("zyxw", "is not one of")):
        with pytest.raises(DatasetError, match=needle):
            read_csv_demos(f, quaternion_order=order)
    with pytest.raises(DatasetError, match="unit 'inch' is not one of m, cm, mm"):
        read_csv_demos(f, unit="inch")
    empty = tmp_path / "empty.csv"
    empty.write_text("# only a comment\n\n")
    with pytest.raises(DatasetError, match="empty"):
        read_csv_demos(empty)
    with pytest.raises(DatasetError, match="file not found"):
        read_csv_demos(tmp_path / "missing.csv")
