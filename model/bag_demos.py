"""Demonstrations from ROS 1 and ROS 2 bags, one demonstration per bag, read with `rosbags`
(no ROS install).

A bag gives its poses one of two ways:

- `geometry_msgs/PoseStamped` on a topic (the bag's only such topic, or the one named);
- TF (`tf2_msgs/TFMessage` on /tf and /tf_static): the transforms of one child frame, from its
  parent frame (named if the child has several).

Messages name their quaternion's parts (x, y, z, w), so the order needs no declaring; positions
are in the declared unit (ROS uses metres). Time is the message's header stamp, from the bag's
first pose (the bag's own time stamps where the headers carry none).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from model.dataset import DatasetError, DemoDataset
from model.demo_rows import assemble

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"


def read_bag_demos(paths: list[Path], unit: str = "m", topic: str | None = None,
                   frame: str | None = None, parent: str | None = None) -> DemoDataset:  # fmt: skip
    """The demonstrations of the bags `paths` (a ROS 1 `.bag` file or a ROS 2 bag folder each):
    PoseStamped on `topic` or, with `frame`, that TF frame's transforms (from `parent`);
    DatasetError, one line naming the bag, for anything it cannot use."""
    labels, times, positions, quats, where = [], [], [], [], []
    for k, path in enumerate(paths):
        t, p, q = _read_one(Path(path), topic, frame, parent)
        labels += [k] * len(t)
        times.append(t)
        positions.append(p)
        quats.append(q)
        where += [f"{path}: message {i}" for i in range(len(t))]
    source = str(paths[0]) if len(paths) == 1 else f"{paths[0]} (and {len(paths) - 1} more)"
    return assemble(labels, np.concatenate(times), np.concatenate(positions),
                    np.concatenate(quats), unit, source, where)  # fmt: skip


def _read_one(path: Path, topic: str | None, frame: str | None, parent: str | None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise DatasetError(f"{path}: file not found")
    rows: list[tuple[float, int, tuple, tuple]] = []  # (stamp s, bag time ns, xyz, wxyz)
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            if frame is None:
                conns = _pose_topic(reader, path, topic)
                for conn, stamp_ns, raw in reader.messages(connections=conns):
                    msg = reader.deserialize(raw, conn.msgtype)
                    rows.append((_stamp(msg.header), stamp_ns, _xyz(msg.pose.position),
                                 _wxyz(msg.pose.orientation)))  # fmt: skip
            else:
                rows = _tf_rows(reader, path, frame, parent)
    except DatasetError:
        raise
    # a damaged bag: besides its readers' errors, rosbags asserts, fails to unpack or meets a
    # corrupt SQLite file (apsw) as it reads the messages; whatever it raises, the file is bad
    except Exception as exc:
        text = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise DatasetError(f"{path}: not a readable ROS bag ({text})") from None
    if not rows:
        what = f"no transforms of frame {frame!r}" if frame is not None else "no poses"
        raise DatasetError(f"{path}: {what} in it")
    stamps = np.array([r[0] for r in rows])
    t = stamps if np.any(stamps != 0.0) else 1e-9 * np.array([r[1] for r in rows], dtype=float)
    return t, np.array([r[2] for r in rows]), np.array([r[3] for r in rows])


def _pose_topic(reader, path: Path, topic: str | None) -> list:
    """The connections of the PoseStamped topic to read."""
    poses = sorted({c.topic for c in reader.connections if c.msgtype == POSE_STAMPED})
    if topic is None:
        if len(poses) != 1:
            have = ", ".join(poses) if poses else "none"
            raise DatasetError(f"{path}: {len(poses)} PoseStamped topics ({have}); name one with "
                               "--topic, or a TF frame with --frame")  # fmt: skip
        topic = poses[0]
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        raise DatasetError(f"{path}: no topic {topic!r} (PoseStamped topics: "
                           f"{', '.join(poses) or 'none'})")  # fmt: skip
    if any(c.msgtype != POSE_STAMPED for c in conns):
        raise DatasetError(f"{path}: topic {topic!r} holds {conns[0].msgtype}, not PoseStamped")
    return conns


def _tf_rows(reader, path: Path, frame: str, parent: str | None) -> list:
    """(stamp, bag time, xyz, wxyz) of each transform of `frame` from `parent` (or its only
    parent) in the bag's TF messages."""
    conns = [c for c in reader.connections if c.msgtype == TF_MESSAGE]
    if not conns:
        raise DatasetError(f"{path}: no TF messages (tf2_msgs/TFMessage) in it")
    found: dict[str, list] = {}
    for conn, stamp_ns, raw in reader.messages(connections=conns):
        for tr in reader.deserialize(raw, conn.msgtype).transforms:
            if tr.child_frame_id.lstrip("/") != frame.lstrip("/"):
                continue
            found.setdefault(tr.header.frame_id.lstrip("/"), []).append(
                (_stamp(tr.header), stamp_ns, _xyz(tr.transform.translation),
                 _wxyz(tr.transform.rotation)))  # fmt: skip
    if parent is not None:
        return found.get(parent.lstrip("/"), [])
    if len(found) > 1:
        raise DatasetError(f"{path}: frame {frame!r} has several parents ({', '.join(found)}); "
                           "name one with --parent")  # fmt: skip
    return next(iter(found.values()), [])


def _stamp(header) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def _xyz(v) -> tuple[float, float, float]:
    return float(v.x), float(v.y), float(v.z)


def _wxyz(q) -> tuple[float, float, float, float]:
    return float(q.w), float(q.x), float(q.y), float(q.z)
