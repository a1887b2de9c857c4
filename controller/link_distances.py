"""Link-obstacle distances: arm capsules against obstacle spheres.

An exact point-segment test (compiled) is the broad phase; it keeps every pair inside the
influence distance (and the nearest pair otherwise, so that the clearance is always measured).
For shapes apart the same compiled pass gives each pair's distance, nearest link point and normal
in closed form, the formula python-fcl evaluates for a sphere and a capsule (tests/controller
check the two agree to rounding). Only pairs whose shapes overlap go to python-fcl, for its
signed distance (penetration depth): the broad phase decides every other pair on its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from controller.dynamics import RobotDynamics
from controller.kernels import capsule_ends, near_pairs
from controller.robot_config import Capsule
from controller.robot_model import RobotModel
from geometry.spheres import Spheres

TOUCHING = 1e-6  # m: pairs the exact broad phase puts closer than this get FCL's signed distance


@dataclass
class DistancePairs:
    """Link-obstacle pairs inside the influence distance, closest first."""

    capsule: np.ndarray  # (n,) capsule index
    obstacle: np.ndarray  # (n,) obstacle index
    distance: np.ndarray  # (n,) m, surface to surface
    link_point: np.ndarray  # (n, 3) nearest point on the capsule, world
    normal: np.ndarray  # (n, 3) unit, from the obstacle towards the link
    min_distance: float  # smallest distance over ALL pairs (inf without obstacles)


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points p (..., 3) to segments a-b (..., 3), broadcasting."""
    ab = b - a
    t = np.einsum("...i,...i->...", p - a, ab) / np.maximum(
        np.einsum("...i,...i->...", ab, ab), 1e-12
    )
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1)


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z column is the unit vector `axis`."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


class LinkDistances:
    """FCL objects for the arm's capsules, placed from the current `RobotDynamics`."""

    def __init__(self, panda: RobotModel, capsules: Sequence[Capsule]) -> None:
        self.capsules = tuple(capsules)
        self.frame_ids = np.array([panda.model.getFrameId(c.link) for c in capsules])
        # joints that move each capsule's link: the first `joint_count` of the serial chain
        frames = panda.model.frames
        self.joint_count = np.array([frames[int(f)].parentJoint for f in self.frame_ids])
        self.a_local = np.array([c.a for c in capsules], dtype=float)
        self.b_local = np.array([c.b for c in capsules], dtype=float)
        self.radius = np.array([c.radius for c in capsules], dtype=float)
        self.labels = [c.label for c in capsules]
        self._objects = []
        local_rot = []
        for c, a, b in zip(capsules, self.a_local, self.b_local, strict=True):
            length = float(np.linalg.norm(b - a))
            local_rot.append(_rotation_z_to(b - a) if length > 1e-9 else np.eye(3))
            self._objects.append(
                fcl.CollisionObject(fcl.Capsule(c.radius, length), fcl.Transform())
            )
        self.local_rot = np.array(local_rot)
        self._spheres: list[tuple[float, fcl.CollisionObject]] = []
        self._request_signed = fcl.DistanceRequest(
            enable_nearest_points=True, enable_signed_distance=True
        )
        self.a_world = np.zeros_like(self.a_local)
        self.b_world = np.zeros_like(self.b_local)
        self._placed = np.zeros(len(capsules), dtype=bool)
        self._cap_rotation = np.tile(np.eye(3), (len(capsules), 1, 1))

    @property
    def capsule_rotation(self) -> np.ndarray:
        """(C, 3, 3) each capsule's axis frame (z along a-b) from the last `place`."""
        return self._cap_rotation

    def place(self, dyn: RobotDynamics) -> None:
        """World endpoints of every capsule for the configuration in `dyn`."""
        self.a_world, self.b_world, rotation = capsule_ends(
            dyn.frames, self.frame_ids, self.a_local, self.b_local, self.local_rot
        )
        self.placed(rotation)

    def placed(self, rotation: np.ndarray) -> None:
        """The capsules were placed (a_world, b_world set; `rotation` their axis frames): their
        FCL objects are placed again when next needed."""
        self._cap_rotation = rotation
        self._placed[:] = False

    def _place_spheres(self, obs: Spheres) -> list[fcl.CollisionObject]:
        """One FCL sphere per obstacle at its current centre (rebuilt if its radius changed)."""
        spheres = self._spheres
        while len(spheres) < len(obs):
            spheres.append((-1.0, fcl.CollisionObject(fcl.Sphere(1.0), fcl.Transform())))
        out = []
        for k, (radius, centre) in enumerate(zip(obs.radius.tolist(), obs.position, strict=True)):
            r, obj = spheres[k]
            if r != radius:
                obj = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform())
                spheres[k] = (radius, obj)
            obj.setTranslation(centre)
            out.append(obj)
        return out

    def compute(
        self, obs: Spheres, influence: float, max_pairs: int, per_obstacle: int | None = None
    ) -> DistancePairs:
        """Pairs closer than `influence`, closest first, after `place`: at most `per_obstacle`
        capsules per obstacle (None: all) and `max_pairs` in all. Leaving out a capsule near a
        sphere lets it move there with no barrier: it can be inside the margin when it is back."""
        if len(obs) == 0:
            e = np.zeros(0)
            return DistancePairs(
                e.astype(int), e.astype(int), e, np.zeros((0, 3)), np.zeros((0, 3)), np.inf
            )
        caps, obst, dist, link_pt, normal = near_pairs(
            self.a_world, self.b_world, self.radius, obs.position, obs.radius,
            influence, max_pairs, len(self.radius) if per_obstacle is None else per_obstacle,
        )  # fmt: skip
        return self.pairs_from(obs, influence, caps, obst, dist, link_pt, normal)

    def pairs_from(self, obs: Spheres, influence: float, caps: np.ndarray, obst: np.ndarray,
                   dist: np.ndarray, link_pt: np.ndarray, normal: np.ndarray) -> DistancePairs:
        """The broad phase's pairs (kernels.near_pairs, closest first) finished: python-fcl's
        signed distance for the overlapping ones, then those inside `influence` kept."""
        if dist[0] <= TOUCHING:  # closest first: some pair overlaps
            overlapping = np.flatnonzero(dist <= TOUCHING)
            self._signed_distances(obs, caps, obst, overlapping, dist, link_pt)
            smallest = float(dist.min())
        else:
            smallest = float(dist[0])
        if dist[-1] < influence:  # the broad phase's pairs, all inside
            return DistancePairs(caps, obst, dist, link_pt, normal, smallest)
        keep = dist < influence
        return DistancePairs(caps[keep], obst[keep], dist[keep], link_pt[keep], normal[keep],
                             smallest)  # fmt: skip

    def _signed_distances(self, obs: Spheres, caps: np.ndarray, obst: np.ndarray,
                          overlapping: np.ndarray, dist: np.ndarray,
                          link_pt: np.ndarray) -> None:  # fmt: skip
        """FCL's signed distance (penetration depth) and nearest link point, into `dist` and
        `link_pt`, for the `overlapping` pairs (indices into the pairs); the normal stays the
        direction from the sphere's centre to the capsule's axis, which FCL's degenerate
        nearest points lack."""
        spheres = self._place_spheres(obs)
        objects, placed = self._objects, self._placed
        for j in overlapping.tolist():
            i = int(caps[j])
            cap = objects[i]
            if not placed[i]:  # FCL's capsule is along its z axis, centred at its origin
                cap.setRotation(self._cap_rotation[i])
                cap.setTranslation(0.5 * (self.a_world[i] + self.b_world[i]))
                placed[i] = True
            result = fcl.DistanceResult()
            dist[j] = fcl.distance(cap, spheres[int(obst[j])], self._request_signed, result)
            link_pt[j] = result.nearest_points[0]
