"""The simulated Panda behind `controller.interface.RobotInterface` (read the joint state, write
the torque), and what the simulated world does besides: its obstacle spheres and task objects,
its physics step, its contacts (sim.mujoco_world observes a run with them)."""

from __future__ import annotations

import mujoco
import numpy as np

from geometry.pose import Pose, pose
from geometry.spheres import Spheres
from sim.panda_scene import HELD_OBJECT_BITS, OBJECT_BITS, PARK_POSITION, PandaScene


class MujocoPanda:
    """Reads joint state from and writes torques to a MuJoCo `MjData`; moves the obstacles."""

    def __init__(self, scene: PandaScene) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self._robot_geom = np.zeros(self.model.ngeom, dtype=bool)
        self._robot_geom[scene.robot_geom_ids] = True
        self._obstacle_geom = np.full(self.model.ngeom, -1)
        self._obstacle_geom[scene.obstacle_geom_ids] = np.arange(len(scene.obstacle_geom_ids))
        for k, mid in enumerate(scene.obstacle_mocap_ids):
            self.data.mocap_pos[mid] = PARK_POSITION + [0, k, 0]
        # the joints' entries of qpos and qvel, as slices where they are contiguous (a slice's
        # copy costs a third of an index array's: read every control step)
        self._qpos_at = _as_slice(np.asarray(scene.joint_qpos_adr))
        self._qvel_at = _as_slice(np.asarray(scene.joint_dof_adr))
        self._mocap_ids = np.asarray(scene.obstacle_mocap_ids, dtype=int)

    # RobotInterface -----------------------------------------------------------------------
    def read_joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.qpos[self._qpos_at].copy(), d.qvel[self._qvel_at].copy()

    def write_torque(self, tau: np.ndarray) -> None:
        self.data.ctrl[:7] = tau

    # simulation side ------------------------------------------------------------------------
    def set_joint_state(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        d, s = self.data, self.scene
        d.qpos[s.joint_qpos_adr] = q
        d.qvel[s.joint_dof_adr] = 0.0 if dq is None else dq
        mujoco.mj_forward(self.model, d)

    def set_obstacles(self, obs: Spheres) -> None:
        """Place the mocap spheres where the obstacles are."""
        n_slots, k = len(self._mocap_ids), len(obs)
        if k > n_slots:
            raise ValueError(f"scene has {n_slots} obstacle slots, got {k} obstacles")
        if k:
            self.data.mocap_pos[self._mocap_ids[:k]] = obs.position

    def set_obstacle_radii(self, radius: np.ndarray) -> None:
        """Resize the obstacle spheres (a perception feed's spheres change size as it sees them)."""
        ids = self.scene.obstacle_geom_ids[: len(radius)]
        self.model.geom_size[ids, 0] = radius
        self.model.geom_rbound[ids] = radius

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def robot_obstacle_contacts(self) -> set[tuple[int, int]]:
        """(robot geom id, obstacle index) for every current MuJoCo contact between the two."""
        d = self.data
        out: set[tuple[int, int]] = set()
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if self._robot_geom[g1] and self._obstacle_geom[g2] >= 0:
                out.add((g1, int(self._obstacle_geom[g2])))
            elif self._robot_geom[g2] and self._obstacle_geom[g1] >= 0:
                out.add((g2, int(self._obstacle_geom[g1])))
        return out

    # task objects (mocap cylinders) -----------------------------------------------------------
    def set_object_pose(self, k: int, position: np.ndarray, quat: np.ndarray) -> None:
        """Place object k (centre of its cylinder; (w,x,y,z) orientation)."""
        mid = self.scene.object_mocap_ids[k]
        self.data.mocap_pos[mid] = position
        self.data.mocap_quat[mid] = quat

    def object_pose(self, k: int) -> Pose:
        mid = self.scene.object_mocap_ids[k]
        return pose(self.data.mocap_pos[mid], self.data.mocap_quat[mid])

    def set_object_held(self, k: int, held: bool) -> None:
        """A held object stops colliding with the robot that carries it (see panda_scene)."""
        g = self.scene.object_geom_ids[k]
        bits = HELD_OBJECT_BITS if held else OBJECT_BITS
        self.model.geom_contype[g], self.model.geom_conaffinity[g] = bits

    def robot_world_contacts(self, world_geoms: np.ndarray) -> set[tuple[int, int]]:
        """(robot geom, other geom) of every current contact of the arm with `world_geoms`."""
        d = self.data
        n = d.ncon
        if n == 0:
            return set()
        g1 = d.contact.geom1[:n]
        g2 = d.contact.geom2[:n]
        robot = self._robot_geom
        other = np.zeros(self.model.ngeom, dtype=bool)
        other[world_geoms] = True
        out: set[tuple[int, int]] = set()
        for a, b in zip(g1.tolist(), g2.tolist(), strict=True):
            if robot[a] and other[b]:
                out.add((a, b))
            elif robot[b] and other[a]:
                out.add((b, a))
        return out

    def geom_distance(self, g1: int, g2: int, distmax: float) -> float:
        """Signed distance between two geoms (negative: penetration), capped at `distmax`."""
        return float(mujoco.mj_geomDistance(self.model, self.data, g1, g2, distmax, None))

    def forward_kinematics(self) -> None:
        """Update body, geom and site poses for the current qpos and mocap poses."""
        mujoco.mj_kinematics(self.model, self.data)

    def body_pose(self, body: int) -> Pose:
        return pose(self.data.xpos[body], self.data.xquat[body])

    def tcp_pose(self) -> Pose:
        """The TCP's pose as MuJoCo computes it."""
        sid = self.scene.tcp_site_id
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[sid])
        return pose(self.data.site_xpos[sid], quat)


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """`index` as the slice it equals when its entries are consecutive, else itself."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index
