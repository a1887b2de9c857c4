"""Build the MuJoCo scene from the SAME URDF that Pinocchio loads (controller.robot_description).

The URDF is edited in memory only: `.dae` visuals are dropped (MuJoCo cannot read them; the STL
collision meshes are used to draw and to collide), the finger joints are removed with the fingers
welded open, and torque motors, a floor, a table and mocap obstacle spheres are added. Optional
task objects (cans, cups) stand on the table as mocap cylinders: a held one is carried kinematically
by setting its mocap pose from the hand (the contact physics of grasping is out of scope).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from controller.robot_config import RobotConfig
from controller.robot_description import description
from controller.robot_model import arm_links

ROBOT_BITS = (1, 2)  # contype, conaffinity of robot geoms: robot-robot pairs never collide
WORLD_BITS = (2, 1)  # table and obstacles: collide with the robot, not with each other
# Task objects: contype 4 and conaffinity 1|2|4, so the bits allow object-robot (1 & 7),
# object-table/obstacle (2 & 7) and object-object (4 & 7) pairs; robot-robot stays off. MuJoCo
# itself skips pairs of bodies that have no degrees of freedom (mocap object vs table or object).
OBJECT_BITS = (4, 7)
# A held object is switched to these bits: no longer collides with the robot that carries it (its
# fingers would otherwise push on the mocap body); its clearance to the table and the other objects
# is measured with mujoco.mj_geomDistance, since MuJoCo does not collide mocap with static bodies.
HELD_OBJECT_BITS = (4, 6)
OBJECT_LIFT = 0.001  # m: objects stand this far above the table top, so resting is not a contact
PARK_POSITION = np.array([5.0, 0.0, 5.0])  # where unused obstacle spheres wait
TABLE_TOP_Z = 0.0  # the robot base stands on the table top
FLOOR_Z = -0.75


@dataclass(frozen=True)
class PandaScene:
    """A compiled scene and the ids a simulation needs."""

    model: mujoco.MjModel
    joint_qpos_adr: np.ndarray  # (7,) qpos addresses of the arm joints
    joint_dof_adr: np.ndarray  # (7,) dof addresses
    robot_geom_ids: np.ndarray
    obstacle_geom_ids: np.ndarray  # one per obstacle slot
    obstacle_mocap_ids: np.ndarray
    link_body_ids: dict[str, int]
    tcp_site_id: int
    table_geom_id: int = -1
    object_names: tuple[str, ...] = ()
    object_geom_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    object_mocap_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    object_body_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def object_index(self, name: str) -> int:
        try:
            return self.object_names.index(name)
        except ValueError:
            raise KeyError(f"scene has no object named {name!r}") from None


class TableObject(Protocol):
    """What `build_scene` needs of a task object: an upright cylinder standing on the table."""

    name: str
    kind: str  # "can" or "cup" (sets the colour)
    position: tuple[float, float]  # x, y of the axis on the table, m
    radius: float
    height: float


OBJECT_RGBA = {"can": [0.75, 0.1, 0.1, 1.0], "cup": [0.2, 0.45, 0.85, 1.0]}


def object_rest_pose(obj: TableObject) -> np.ndarray:
    """Centre (x, y, z) of an object's cylinder standing upright on the table."""
    x, y = obj.position
    return np.array([x, y, TABLE_TOP_Z + OBJECT_LIFT + 0.5 * obj.height])


def _urdf_for_mujoco(cfg: RobotConfig) -> str:
    urdf = description(cfg.description).urdf
    meshes = {p.parent for p in description(cfg.description).collision_meshes().values()}
    if len(meshes) != 1:
        raise ValueError(f"{urdf}: the collision meshes are not in one folder")
    root = ET.parse(urdf).getroot()
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(
        ext,
        "compiler",
        meshdir=str(meshes.pop()),
        strippath="true",
        fusestatic="false",
        discardvisual="false",
        balanceinertia="false",
    )
    return ET.tostring(root, encoding="unicode")


def _weld_fingers(spec: mujoco.MjSpec, cfg: RobotConfig) -> None:
    for eq in list(spec.equalities):  # the URDF's <mimic> between the two fingers
        if eq.name1 in cfg.finger_joints or eq.name2 in cfg.finger_joints:
            spec.delete(eq)
    for name in cfg.finger_joints:
        joint = spec.joint(name)
        body = joint.parent
        axis = np.asarray(joint.axis, dtype=float)
        body.pos = np.asarray(body.pos) + cfg.finger_opening * axis / np.linalg.norm(axis)
        spec.delete(joint)


def build_scene(
    cfg: RobotConfig,
    obstacle_radii: Sequence[float] = (),
    slots: int = 4,
    objects: Sequence[TableObject] = (),
) -> PandaScene:
    """The arm on a table with `max(slots, len(obstacle_radii))` mocap obstacle spheres.

    `objects` (default none) adds upright mocap cylinders on the table (bits `OBJECT_BITS`), so
    MuJoCo detects their contacts with the robot. MuJoCo never collides two bodies without degrees
    of freedom (a mocap object with the table or another object): measure those with
    `mujoco.mj_geomDistance` (see `app.record_demos`).
    """
    spec = mujoco.MjSpec.from_string(_urdf_for_mujoco(cfg))
    spec.modelname = f"geoskill_{cfg.description}"
    spec.option.timestep = cfg.control_period
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    _weld_fingers(spec, cfg)

    for i, geom in enumerate(spec.geoms):
        body = geom.parent.name
        geom.name = f"{body}_collision{i}"
        geom.contype, geom.conaffinity = ROBOT_BITS
        geom.rgba = [0.92, 0.92, 0.95, 1.0] if "finger" not in body else [0.3, 0.3, 0.3, 1.0]

    for i, name in enumerate(cfg.joint_names):
        act = spec.add_actuator(name=f"motor{i + 1}", target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        act.ctrllimited = True
        act.ctrlrange = [-cfg.torque_limit[i], cfg.torque_limit[i]]
        if cfg.armature[i]:  # the motor's reflected inertia, as the controller's model has it
            spec.joint(name).armature = cfg.armature[i]

    tcp = spec.body(cfg.tcp_frame)
    tcp.add_site(name="tcp", size=[0.005, 0, 0], rgba=[1, 0, 0, 0.6])

    world = spec.worldbody
    world.add_light(name="sun", pos=[0.5, -0.5, 2.5], dir=[-0.2, 0.2, -1.0])
    floor = world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1])
    floor.pos = [0, 0, FLOOR_Z]
    floor.rgba = [0.55, 0.6, 0.65, 1]
    table = world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.7, 0.8, 0.025])
    table.pos = [0.35, 0.0, TABLE_TOP_Z - 0.025]
    table.rgba = [0.62, 0.45, 0.3, 1]
    for geom in (floor, table):
        geom.contype, geom.conaffinity = WORLD_BITS

    radii = list(obstacle_radii) + [0.05] * max(0, slots - len(obstacle_radii))
    for k, r in enumerate(radii):
        if not r > 0:
            raise ValueError(f"obstacle {k}: radius must be positive (got {r})")
        body = world.add_body(name=f"obstacle{k}", mocap=True, pos=PARK_POSITION + [0, k, 0])
        geom = body.add_geom(name=f"obstacle{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0])
        geom.contype, geom.conaffinity = WORLD_BITS
        geom.rgba = [0.85, 0.2, 0.15, 0.8]

    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise ValueError(f"object names must be unique (got {names})")
    for o in objects:
        if not (o.radius > 0 and o.height > 0):
            raise ValueError(f"object {o.name}: radius and height must be positive")
        body = world.add_body(name=f"object_{o.name}", mocap=True, pos=object_rest_pose(o))
        geom = body.add_geom(
            name=f"object_{o.name}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[o.radius, 0.5 * o.height, 0],
        )
        geom.contype, geom.conaffinity = OBJECT_BITS
        geom.rgba = OBJECT_RGBA.get(o.kind, [0.5, 0.5, 0.5, 1.0])

    model = spec.compile()
    prefix = description(cfg.description).prefix
    jnt = [model.joint(n).id for n in cfg.joint_names]
    robot_geoms = [
        g
        for g in range(model.ngeom)
        if model.geom_contype[g] == ROBOT_BITS[0]
        and model.body(model.geom_bodyid[g]).name.startswith(f"{prefix}_")
    ]
    return PandaScene(
        model=model,
        joint_qpos_adr=np.array([model.jnt_qposadr[j] for j in jnt]),
        joint_dof_adr=np.array([model.jnt_dofadr[j] for j in jnt]),
        robot_geom_ids=np.array(robot_geoms),
        obstacle_geom_ids=np.array([model.geom(f"obstacle{k}").id for k in range(len(radii))]),
        obstacle_mocap_ids=np.array(
            [model.body_mocapid[model.body(f"obstacle{k}").id] for k in range(len(radii))]
        ),
        link_body_ids={name: model.body(name).id for name in (*arm_links(cfg), cfg.tcp_frame)},
        tcp_site_id=model.site("tcp").id,
        table_geom_id=model.geom("table").id,
        object_names=tuple(names),
        object_geom_ids=np.array([model.geom(f"object_{n}").id for n in names], dtype=int),
        object_mocap_ids=np.array(
            [model.body_mocapid[model.body(f"object_{n}").id] for n in names], dtype=int
        ),
        object_body_ids=np.array([model.body(f"object_{n}").id for n in names], dtype=int),
    )
