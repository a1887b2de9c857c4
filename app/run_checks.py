"""What `run-controller` checks of a scenario against the robot before it runs anything: the
robot file against the URDF and the simulated table, a start configuration within the joint
limits, every given TCP pose inside the workspace. Each problem is a ConfigError naming the file,
the key and the reason."""

from __future__ import annotations

import numpy as np

from app.pose_checks import TABLE_TOP_Z, workspace_problem
from controller.robot_config import RobotConfig
from controller.robot_model import build_robot_model
from geometry.spheres import Spheres
from model.config_io import ConfigError
from sim.scenario import GeodesicPath, Scenario


def check_robot(cfg: RobotConfig, robot_source: str) -> None:
    """The robot file's names against the URDF (joints, TCP frame, capsule links), and its table
    barrier against the simulated table: a plane below the table top would let links into it."""
    try:
        build_robot_model(cfg)
    except ValueError as exc:
        raise ConfigError(f"{robot_source}: {str(exc).removeprefix('robot config: ')}") from None
    height = cfg.qp.table_height
    if height is not None and height < TABLE_TOP_Z:
        raise ConfigError(
            f"{robot_source}: qp.table_height: {height} m is below the simulated table top "
            f"({TABLE_TOP_Z} m): the table barrier would let the arm's links into the table"
        )


def check_scenario(sc: Scenario, cfg: RobotConfig, source: str) -> None:
    """A start within the robot's joint limits and every given pose inside the workspace."""
    if sc.start is not None and sc.start.joint is not None:
        lo, hi = np.array(cfg.position_min), np.array(cfg.position_max)
        for i, v in enumerate(sc.start.joint):
            if not lo[i] <= v <= hi[i]:
                raise ConfigError(
                    f"{source}: start.joint[{i}]: {v} rad is outside the robot's joint limits "
                    f"[{lo[i]}, {hi[i]}]"
                )
    for key, pose in _given_poses(sc):
        why = workspace_problem(np.array(pose[:3]))
        if why is not None:
            raise ConfigError(f"{source}: {key}: {why}")


def _given_poses(sc: Scenario) -> list[tuple[str, tuple[float, ...]]]:
    """(key, pose) of each TCP pose the scenario gives (not those taken from the skill's demos)."""
    out: list[tuple[str, tuple[float, ...]]] = []
    if sc.start is not None and sc.start.pose is not None:
        out.append(("start.pose", sc.start.pose))
    if isinstance(sc.path, GeodesicPath):
        for end in ("start", "goal"):
            ref = getattr(sc.path, end)
            if ref.pose is not None:
                out.append((f"path.{end}.pose", ref.pose))
    else:
        out += [(f"path.poses[{i}]", p) for i, p in enumerate(sc.path.poses)]
    if sc.replace_path is not None:
        out += [(f"replace_path.poses[{i}]", p) for i, p in enumerate(sc.replace_path.poses)]
    return out


def start_overlap_problem(
    cfg: RobotConfig, q0: np.ndarray, obstacles: Spheres, margin: float
) -> str | None:
    """Why the run cannot start safely, or None: an obstacle that at t = 0 is already within the
    safety margin of a link (exact capsule-sphere surface distance, python-fcl). No torque can
    keep a margin that is broken before the first step; such a run is refused, not counted."""
    from controller.dynamics import RobotDynamics
    from controller.link_distances import LinkDistances

    if len(obstacles) == 0:
        return None
    panda = build_robot_model(cfg)
    dyn = RobotDynamics(panda)
    dyn.update(np.asarray(q0, dtype=float), np.zeros(7))
    ld = LinkDistances(panda, cfg.capsules)
    ld.place(dyn)
    n_caps = len(cfg.capsules)
    pairs = ld.compute(obstacles, np.inf, n_caps * len(obstacles), n_caps)
    worst = int(np.argmin(pairs.distance))
    d = float(pairs.distance[worst])
    if d >= margin:
        return None
    k = int(pairs.obstacle[worst])
    link = cfg.capsules[int(pairs.capsule[worst])].label
    c = ", ".join(f"{v:.3f}" for v in obstacles.position[k])
    return (f"obstacles[{k}] (radius {obstacles.radius[k]:g} m at ({c}) at t = 0) is "
            f"{1e3 * d:.1f} mm from {link}, inside the safety margin ({1e3 * margin:.0f} mm): "
            "the run cannot start safely")  # fmt: skip
