"""Capsule fitting: the optimiser, the distance helper, and the capsules of configs/robots/ (the
Panda's and the FR3's, each against its own collision meshes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial import ConvexHull

from controller.robot_description import description
from sim.capsule_fit import (
    capsule_volume,
    finger_points,
    fit_capsule,
    mesh_points,
    point_segment_distance,
)

ROBOTS = Path(__file__).resolve().parents[2] / "configs" / "robots"
MAX_RATIO = 3.0  # capsule volume / convex-hull volume of the points it holds


def _sample_capsule_surface(
    rng: np.random.Generator, a: np.ndarray, b: np.ndarray, r: float, n: int
) -> np.ndarray:
    """n points on the surface of the capsule a-b of radius r (cylinder side and both caps)."""
    axis = (b - a) / np.linalg.norm(b - a)
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    side = a + rng.uniform(0.0, 1.0, (n, 1)) * (b - a)
    side += r * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    along = dirs @ axis
    caps = np.where((along < 0)[:, None], a, b) + r * dirs
    return np.vstack([side, caps])


def test_fit_recovers_known_capsule() -> None:
    rng = np.random.default_rng(7)
    a, b, r = np.array([0.1, -0.05, 0.2]), np.array([-0.08, 0.12, 0.05]), 0.06
    pts = _sample_capsule_surface(rng, a, b, r, 1500)
    pts = np.vstack([pts, a + rng.uniform(0, 1, (300, 1)) * (b - a)])  # interior points too
    fa, fb, fr = fit_capsule(pts)
    assert np.all(point_segment_distance(pts, fa, fb) < fr)
    true_vol, fit_vol = capsule_volume(a, b, r), capsule_volume(fa, fb, fr)
    assert abs(fit_vol - true_vol) / true_vol < 0.10, (fit_vol, true_vol)


def test_fit_is_tighter_than_pca_box_capsule() -> None:
    """A flat box: the fit must beat the naive capsule around the principal axis' full extent."""
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.0, 1.0, (400, 3)) * [0.2, 0.05, 0.03]
    fa, fb, fr = fit_capsule(pts)
    assert np.all(point_segment_distance(pts, fa, fb) < fr)
    naive_a, naive_b = np.array([pts[:, 0].min(), 0, 0]), np.array([pts[:, 0].max(), 0, 0])
    naive_r = point_segment_distance(pts, naive_a, naive_b).max()
    assert capsule_volume(fa, fb, fr) < 0.9 * capsule_volume(naive_a, naive_b, naive_r)


@pytest.mark.parametrize(
    ("a", "b"),
    [
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.3, -0.2, 0.5], [-0.4, 0.6, 0.1]),
        ([0.2, 0.2, 0.2], [0.2, 0.2, 0.2]),  # degenerate: a point
    ],
)
def test_point_segment_distance_matches_brute_force(a: list[float], b: list[float]) -> None:
    rng = np.random.default_rng(11)
    pa, pb = np.array(a), np.array(b)
    pts = rng.uniform(-1.5, 1.5, (60, 3))
    pts[:5] = pa + np.linspace(0.0, 1.0, 5)[:, None] * (pb - pa)  # points on the segment
    t = np.linspace(0.0, 1.0, 20001)
    samples = pa + t[:, None] * (pb - pa)
    brute = np.linalg.norm(pts[:, None, :] - samples[None], axis=2).min(axis=1)
    d = point_segment_distance(pts, pa, pb)
    assert d.shape == (60,)
    assert np.all(d <= brute + 1e-12)  # the exact distance never exceeds a sampled one
    assert np.allclose(d, brute, atol=np.linalg.norm(pb - pa) / 20000 + 1e-12)
    assert np.allclose(d[:5], 0.0, atol=1e-12)


def test_finger_points_are_mirrored_boxes() -> None:
    pts = finger_points(0.04)
    assert pts.shape == (64, 3)
    left, right = pts[:32], pts[32:]
    assert np.all(left[:, 1] > 0) and np.all(right[:, 1] < 0)
    mirrored = right * [1.0, -1.0, 1.0]
    assert np.linalg.norm(left[:, None] - mirrored[None], axis=2).min(axis=1).max() < 1e-12
    # opening moves each finger by the joint travel along its axis
    shift = finger_points(0.0) - pts
    assert np.allclose(shift[:32], [0.0, -0.04, 0.0]) and np.allclose(shift[32:], [0.0, 0.04, 0.0])


def _entries(robot: str) -> list[dict]:
    return yaml.safe_load((ROBOTS / f"{robot}.yaml").read_text())["capsules"]


def _label(c: dict) -> str:
    return c.get("name") or c["link"]


@pytest.mark.parametrize("robot", ["panda", "fr3"])
def test_config_covers_every_link_and_the_fingers(robot: str) -> None:
    d = description(robot)
    labels = [_label(c) for c in _entries(robot)]
    assert sorted(labels) == sorted([*d.links, "fingers"])
    assert next(c for c in _entries(robot) if _label(c) == "fingers")["link"] == d.hand


@pytest.mark.parametrize(
    ("robot", "entry"),
    [(robot, e) for robot in ("panda", "fr3") for e in _entries(robot)],
    ids=lambda v: v if isinstance(v, str) else _label(v),
)
def test_config_capsule_is_conservative_and_tight(robot: str, entry: dict) -> None:
    pts = (finger_points(robot=robot) if entry.get("name") == "fingers"
           else mesh_points(entry["link"], robot))  # fmt: skip
    a, b, r = np.array(entry["a"]), np.array(entry["b"]), float(entry["radius"])
    d = point_segment_distance(pts, a, b)
    vol, hull = capsule_volume(a, b, r), ConvexHull(pts).volume
    print(
        f"\n{_label(entry):<12} capsule {vol:.4e} m^3  hull {hull:.4e} m^3  "
        f"ratio {vol / hull:.3f}  margin {1e3 * (r - d.max()):.3f} mm"
    )
    assert d.max() < r, f"{_label(entry)}: vertex {d.max():.6f} m from the axis, radius {r}"
    assert vol / hull < MAX_RATIO
