"""ROS bags: PoseStamped from a ROS 2 bag and TF from a ROS 1 bag, written here with rosbags, read
back as demonstrations (one per bag) in metres; bags that hold no usable poses refused in one
line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from model.bag_demos import read_bag_demos
from model.dataset import DatasetError

RNG = np.random.default_rng(3)
Q = RNG.normal(size=(6, 4))
Q /= np.linalg.norm(Q, axis=1, keepdims=True)
P = RNG.uniform(-0.5, 0.5, size=(6, 3))
T = 1700000000.25 + 0.01 * np.arange(6)


def _stamp(ts, t: float):
    return ts.types["builtin_interfaces/msg/Time"](sec=int(t), nanosec=round((t % 1) * 1e9))


def _pose(ts, k: int, scale: float):
    m = ts.types
    return m["geometry_msgs/msg/Pose"](
        position=m["geometry_msgs/msg/Point"](x=scale * P[k, 0], y=scale * P[k, 1],
                                              z=scale * P[k, 2]),
        orientation=m["geometry_msgs/msg/Quaternion"](x=Q[k, 1], y=Q[k, 2], z=Q[k, 3], w=Q[k, 0]),
    )  # fmt: skip


def ros2_pose_bag(path: Path, topics: tuple[str, ...] = ("/tcp",), scale: float = 1.0) -> Path:
    ts = get_typestore(Stores.ROS2_HUMBLE)
    PoseStamped, Header = ts.types["geometry_msgs/msg/PoseStamped"], ts.types["std_msgs/msg/Header"]
    with Writer2(path, version=9) as w:
        for topic in topics:
            c = w.add_connection(topic, PoseStamped.__msgtype__, typestore=ts)
            for k in range(len(T)):
                msg = PoseStamped(header=Header(stamp=_stamp(ts, T[k]), frame_id="base"),
                                  pose=_pose(ts, k, scale))  # fmt: skip
                w.write(c, int(T[k] * 1e9), ts.serialize_cdr(msg, PoseStamped.__msgtype__))
    return path


def ros1_tf_bag(path: Path, parents: tuple[str, ...] = ("world",)) -> Path:
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                   "tf2_msgs/msg/TFMessage"))  # fmt: skip
    m = ts.types
    TF = m["tf2_msgs/msg/TFMessage"]
    with Writer1(path) as w:
        c = w.add_connection("/tf", TF.__msgtype__, typestore=ts)
        for k in range(len(T)):
            pose = _pose(ts, k, 1.0)
            transforms = [m["geometry_msgs/msg/TransformStamped"](
                header=m["std_msgs/msg/Header"](seq=k, stamp=_stamp(ts, T[k]), frame_id=parent),
                child_frame_id=child,
                transform=m["geometry_msgs/msg/Transform"](
                    translation=m["geometry_msgs/msg/Vector3"](x=pose.position.x,
                                                               y=pose.position.y,
                                                               z=pose.position.z),
                    rotation=pose.orientation),
            ) for parent in parents for child in ("tcp", "camera")]  # fmt: skip
            raw = ts.serialize_ros1(TF(transforms=transforms), TF.__msgtype__)
            w.write(c, int(T[k] * 1e9), raw)
    return path


def test_pose_stamped_bags_are_one_demo_each_in_metres(tmp_path):
    a = ros2_pose_bag(tmp_path / "a", scale=1000.0)
    b = ros2_pose_bag(tmp_path / "b", scale=1000.0)
    ds = read_bag_demos([a, b], unit="mm")
    assert ds.demo.tolist() == [0] * 6 + [1] * 6
    np.testing.assert_allclose(ds.position, np.vstack([P, P]), atol=1e-12)
    np.testing.assert_allclose(ds.orientation, np.vstack([Q, Q]), atol=1e-12)
    np.testing.assert_allclose(ds.time[:6], T - T[0], atol=1e-6)  # from the header stamps


def test_a_tf_frame_is_read_from_its_parent(tmp_path):
    bag = ros1_tf_bag(tmp_path / "tf.bag")
    ds = read_bag_demos([bag], frame="tcp")
    np.testing.assert_allclose(ds.position, P, atol=1e-12)
    np.testing.assert_allclose(ds.orientation, Q, atol=1e-12)
    two = ros1_tf_bag(tmp_path / "two.bag", parents=("world", "base"))
    with pytest.raises(DatasetError, match="several parents"):
        read_bag_demos([two], frame="tcp")
    assert len(read_bag_demos([two], frame="tcp", parent="base").demo) == len(T)


@pytest.mark.parametrize(
    ("make", "kwargs", "needle"),
    [
        (lambda p: ros2_pose_bag(p, ("/a", "/b")), {}, "2 PoseStamped topics (/a, /b)"),
        (lambda p: ros2_pose_bag(p), {"topic": "/nope"}, "no topic '/nope'"),
        (lambda p: ros2_pose_bag(p), {"frame": "tcp"}, "no TF messages"),
        (lambda p: ros1_tf_bag(p.with_suffix(".bag")), {}, "0 PoseStamped topics"),
        (lambda p: ros1_tf_bag(p.with_suffix(".bag")), {"frame": "hand"},
         "no transforms of frame 'hand'"),
        (lambda p: p, {}, "file not found"),
        (lambda p: (p.with_suffix(".bag").write_bytes(b"not a bag"), p.with_suffix(".bag"))[1],
         {}, "not a readable ROS bag"),
    ],
)
def test_bags_without_usable_poses_get_one_line(tmp_path, make, kwargs, needle):
    bag = make(tmp_path / "x")
    with pytest.raises(DatasetError) as exc:
        read_bag_demos([bag], **kwargs)
    msg = str(exc.value)
    assert msg.startswith(str(bag)) and needle in msg and "\n" not in msg, msg


@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_a_damaged_bag_gets_one_line_never_a_traceback(tmp_path, kind):
    """Bytes flipped across the file, one place at a time: the bag reads (the damage missed
    what matters) or is refused in one line naming it."""
    if kind == "ros1":
        good = ros1_tf_bag(tmp_path / "good.bag").read_bytes()
        kwargs = {"frame": "tcp"}
    else:
        good = (ros2_pose_bag(tmp_path / "good") / "good.db3").read_bytes()
        kwargs = {}
    refused = 0
    for k, at in enumerate(range(0, len(good), max(1, len(good) // 60))):
        bad = bytearray(good)
        bad[at] ^= 0xFF
        if kind == "ros1":
            bag = tmp_path / f"bad{k}.bag"
            bag.write_bytes(bytes(bad))
        else:
            bag = tmp_path / f"bad{k}"
            bag.mkdir()
            (bag / "metadata.yaml").write_text(
                (tmp_path / "good" / "metadata.yaml").read_text().replace("good.db3", "bad.db3"))
            (bag / "bad.db3").write_bytes(bytes(bad))
        try:
            read_bag_demos([bag], **kwargs)
        except DatasetError as exc:
            assert str(exc).startswith(str(bag)) and "\n" not in str(exc)
            refused += 1
    assert refused > 0
