"""`geoskill import`: CSV files and ROS bags into a dataset that `geoskill train` reads; bad
input gets one line naming the file or argument, exit code 2, and leaves no output (an existing
one untouched)."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import geoskill
from model.dataset import load_dataset
from tests.model.test_bag_demos import P, Q, ros1_tf_bag, ros2_pose_bag
from tests.model.test_csv_demos import GOOD, _rows, write_csv


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = geoskill(["import", *argv])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out.strip(), out.err.strip()


def test_csv_files_are_joined_into_one_dataset(tmp_path, capsys):
    a = write_csv(tmp_path / "a.csv", GOOD, _rows())
    b = write_csv(tmp_path / "b.csv", GOOD, [[7, *r[1:]] for r in _rows()] + _rows())
    out = tmp_path / "d.npz"
    code, said, _ = _run([str(a), str(b), "--out", str(out), "--unit", "cm"], capsys)
    assert code == 0 and "3 demos, 9 poses" in said and str(out) in said
    ds = load_dataset(out)
    assert ds.demo.tolist() == [0] * 3 + [1] * 3 + [2] * 3
    np.testing.assert_allclose(ds.position[0], [0.004, 0.0, 0.003])
    assert str(np.load(out)["position_unit"]) == "m"


def test_bags_import_by_topic_or_tf_frame(tmp_path, capsys):
    out = tmp_path / "pose.npz"
    bag = ros2_pose_bag(tmp_path / "run1")
    assert _run([str(bag), "--out", str(out), "--topic", "/tcp"], capsys)[0] == 0
    np.testing.assert_allclose(load_dataset(out).position, P, atol=1e-12)
    tf = ros1_tf_bag(tmp_path / "run2.bag")
    out2 = tmp_path / "tf.npz"
    argv = [str(tf), "--out", str(out2), "--frame", "tcp", "--parent", "world"]
    assert _run(argv, capsys)[0] == 0
    np.testing.assert_allclose(load_dataset(out2).orientation, Q, atol=1e-12)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["{csv}", "--out", "{dir}/d.txt"], "--out: {dir}/d.txt: must end in .npz"),
        (["{csv}", "--out", "{out}", "--unit", "inch"], "invalid choice: 'inch'"),
        (["{csv}", "{bag}", "--out", "{out}"], "give CSV files or bags, not both"),
        (["{csv}", "--out", "{out}", "--frame", "tcp"], "for bags, not CSV files"),
        (["{bag}", "--out", "{out}", "--quaternion-order", "xyzw"], "for CSV files"),
        (["{bag}", "--out", "{out}", "--parent", "world"], "--parent: needs --frame"),
        (["{bag}", "--out", "{out}", "--topic", "/a", "--frame", "b"], "give one"),
        (["{dir}/missing.csv", "--out", "{out}"], "missing.csv: file not found"),
        (["{bad}", "--out", "{out}"], "line 3, column 'y': 'abc' is not a number"),
    ],
)
def test_bad_input_gets_one_line_and_leaves_the_output_alone(tmp_path, capsys, argv, needle):
    paths = {"csv": write_csv(tmp_path / "a.csv", GOOD, _rows()),
             "bad": write_csv(tmp_path / "bad.csv", GOOD, _rows((1, 3, "abc"))),
             "bag": ros2_pose_bag(tmp_path / "bag"), "dir": tmp_path,
             "out": tmp_path / "old.npz"}  # fmt: skip
    old = b"an earlier dataset"
    paths["out"].write_bytes(old)
    code, _, err = _run([a.format(**paths) for a in argv], capsys)
    assert code == 2 and needle.format(**paths) in err and "\n" not in err, err
    assert "Traceback" not in err
    assert paths["out"].read_bytes() == old
    assert not (tmp_path / "d.txt").exists()
