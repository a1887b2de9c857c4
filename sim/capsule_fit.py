"""Fit one conservative, tight collision capsule per arm link (run:
`geoskill capsules [--robot panda|fr3]`).

A capsule is the set of points within `radius` of the segment a-b, in the link's frame. The fit
minimises the capsule volume subject to containing every vertex of the link's collision mesh (or,
for `fingers`, every corner of the finger collision boxes, in the hand's frame), read from the
robot's own URDF (controller.robot_description).
"""

from __future__ import annotations

import contextlib
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import trimesh
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from controller.link_distances import segment_point_distance
from controller.robot_description import RobotDescription, description

PAD = 1e-4  # m, added to the fitted radius so containment is strict
DECIMALS = 4


def mesh_points(link: str, robot: str = "panda") -> np.ndarray:
    """(N,3) vertices of a link's collision mesh, in the link's frame."""
    mesh = trimesh.load(description(robot).collision_mesh(link), force="mesh")
    return np.asarray(mesh.vertices, dtype=float)


def _origin(elem: ET.Element | None) -> np.ndarray:
    """4x4 transform of a URDF `<origin xyz rpy>` element (identity when absent)."""
    T = np.eye(4)
    if elem is not None:
        xyz = [float(v) for v in elem.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in elem.get("rpy", "0 0 0").split()]
        T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF: R = Rz(y) Ry(p) Rx(r)
        T[:3, 3] = xyz
    return T


def finger_points(opening: float = 0.04, robot: str = "panda") -> np.ndarray:
    """(N,3) corners of every finger collision box, both fingers, in the hand's frame.

    `opening` is the position of each prismatic finger joint (0.04 m = fully open).
    """
    d: RobotDescription = description(robot)
    root = ET.parse(d.urdf).getroot()
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    out: list[np.ndarray] = []
    for finger in d.fingers:
        joint = next(j for j in root.iter("joint") if j.find("child").get("link") == finger)
        if joint.find("parent").get("link") != d.hand:
            raise ValueError(f"{finger} is not attached to {d.hand}")
        axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])
        slide = np.eye(4)
        slide[:3, 3] = axis * opening
        T_finger = _origin(joint.find("origin")) @ slide
        link = next(lk for lk in root.iter("link") if lk.get("name") == finger)
        for col in link.iter("collision"):
            box = col.find("geometry/box")
            if box is None:
                raise ValueError(f"{finger}: expected only <box> collision shapes")
            half = np.array([float(v) for v in box.get("size").split()]) / 2.0
            T = T_finger @ _origin(col.find("origin"))
            out.append((signs * half) @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) Euclidean distance of each point to the segment a-b (a point when a == b)."""
    p = np.atleast_2d(np.asarray(points, float))
    return segment_point_distance(np.asarray(a, float), np.asarray(b, float), p)


def capsule_volume(a: np.ndarray, b: np.ndarray, radius: float) -> float:
    """Volume of the capsule: cylinder pi r^2 L plus a ball 4/3 pi r^3."""
    length = float(np.linalg.norm(np.asarray(b, float) - np.asarray(a, float)))
    return math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3


def _pca_start(p: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Endpoints along `axis` through the centroid, shrunk from the extent by the lateral radius."""
    c = p.mean(axis=0)
    s = (p - c) @ axis
    lateral = np.linalg.norm((p - c) - s[:, None] * axis, axis=1).max()
    lo, hi = s.min() + lateral, s.max() - lateral
    if lo > hi:
        lo = hi = 0.5 * (s.min() + s.max())
    return np.concatenate([c + lo * axis, c + hi * axis])


def fit_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Minimum-volume capsule (a, b, radius) that contains every point, radius padded by PAD."""
    p = np.asarray(points, float)
    with contextlib.suppress(QhullError):  # flat clouds keep all their points
        p = p[ConvexHull(p).vertices]  # a capsule holds the points iff it holds their hull's

    def volume(x: np.ndarray) -> float:
        return capsule_volume(x[:3], x[3:], point_segment_distance(p, x[:3], x[3:]).max())

    centred = p - p.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]  # principal axis first
    best: np.ndarray | None = None
    for axis in axes:  # the principal axis, and the others in case they fit better
        x = _pca_start(p, axis)
        for method in ("Nelder-Mead", "Powell", "Nelder-Mead"):
            opts = {"xatol": 1e-7, "fatol": 1e-12, "maxiter": 20000, "adaptive": True}
            if method == "Powell":
                opts = {"xtol": 1e-7, "ftol": 1e-12, "maxiter": 20000}
            x = minimize(volume, x, method=method, options=opts).x
        if best is None or volume(x) < volume(best):
            best = x
    a, b = best[:3].copy(), best[3:].copy()
    return a, b, float(point_segment_distance(p, a, b).max()) + PAD


def round_capsule(
    points: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Round endpoints to DECIMALS and the radius UP, keeping strict containment with the pad."""
    scale = 10.0**DECIMALS
    a_r = np.round(a, DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    b_r = np.round(b, DECIMALS) + 0.0
    need = max(radius, float(point_segment_distance(points, a_r, b_r).max()) + PAD)
    r = math.ceil(need * scale) / scale
    while point_segment_distance(points, a_r, b_r).max() >= r:  # float guard
        r += 1.0 / scale
    return a_r, b_r, round(r, DECIMALS)


def _fmt(v: Sequence[float]) -> str:
    return "[" + ", ".join(repr(round(float(x), DECIMALS) + 0.0) for x in v) + "]"


def fit_all(robot: str = "panda") -> list[dict]:
    """Rounded capsules for every link and the fingers, with their points and volumes."""
    d = description(robot)
    clouds = [(link, "", mesh_points(link, robot)) for link in d.links]
    clouds.append((d.hand, "fingers", finger_points(robot=robot)))
    out = []
    for link, name, pts in clouds:
        a, b, r = round_capsule(pts, *fit_capsule(pts))
        vol, hull = capsule_volume(a, b, r), ConvexHull(pts).volume
        out.append(
            {
                "link": link,
                "name": name,
                "a": a,
                "b": b,
                "radius": r,
                "volume": vol,
                "hull_volume": hull,
                "ratio": vol / hull,
            }
        )
    return out


def yaml_block(capsules: list[dict]) -> str:
    """The `capsules:` YAML block (one flow mapping per capsule)."""
    lines = ["capsules:"]
    for c in capsules:
        name = f" name: {c['name']}," if c["name"] else ""
        lines.append(
            f"  - {{link: {c['link']},{name} a: {_fmt(c['a'])}, b: {_fmt(c['b'])}, "
            f"radius: {c['radius']!r}}}"
        )
    return "\n".join(lines) + "\n"
