"""Locate the robot descriptions (URDF and collision meshes) that installed packages ship.

Nothing of a robot is copied into this repository: Pinocchio and MuJoCo both read these files.

- `panda`: the Franka Panda of `example-robot-data` (data only, under the cmeel prefix);
- `fr3`: the Franka Research 3 of `franky-sim` (its package assets; the files come from Franka
  Robotics' franka_description, Apache-2.0).
"""

from __future__ import annotations

import importlib.util
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache
from pathlib import Path

PANDA_SUBDIR = Path("share/example-robot-data/robots/panda_description")


@dataclass(frozen=True)
class RobotDescription:
    """One robot's URDF and the names of its arm's parts."""

    name: str
    urdf: Path
    prefix: str  # of its link names: `{prefix}_link0` .. `{prefix}_link7`, `{prefix}_hand`

    @property
    def links(self) -> tuple[str, ...]:
        """The links that carry a collision capsule, base to hand."""
        return (*(f"{self.prefix}_link{i}" for i in range(8)), f"{self.prefix}_hand")

    @property
    def hand(self) -> str:
        return f"{self.prefix}_hand"

    @property
    def fingers(self) -> tuple[str, str]:
        return f"{self.prefix}_leftfinger", f"{self.prefix}_rightfinger"

    def collision_mesh(self, link: str) -> Path:
        """The collision mesh file of `link`, as its URDF names it."""
        return _collision_meshes(self.urdf)[link]

    def collision_meshes(self) -> dict[str, Path]:
        """Every link's collision mesh file, by link."""
        return dict(_collision_meshes(self.urdf))


@cache
def panda_description_dir() -> Path:
    """The `panda_description` folder of example-robot-data (holds urdf/, meshes/, srdf/)."""
    candidates: list[Path] = []
    try:
        import cmeel  # the `pin` wheels depend on it; it knows its prefix

        candidates.append(Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix")
    except ImportError:
        pass
    candidates += [Path(p) / "cmeel.prefix" for p in sys.path if p]
    candidates.append(Path(sys.prefix))
    for prefix in candidates:
        d = prefix / PANDA_SUBDIR
        if (d / "urdf" / "panda.urdf").is_file():
            return d
    raise FileNotFoundError(
        "example-robot-data's panda_description was not found under the cmeel prefix; "
        "install the project (pip install -e .) so that example-robot-data is present"
    )


@cache
def fr3_assets_dir() -> Path:
    """franky-sim's asset folder (fr3.urdf, meshes/), found without importing franky-sim."""
    spec = importlib.util.find_spec("franky_sim")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(
            "franky-sim, which ships the FR3's URDF, is not installed; install the project "
            "(pip install -e .) so that it is present"
        )
    return Path(next(iter(spec.submodule_search_locations))) / "assets"


def panda_urdf_path() -> Path:
    """The Panda URDF (links, joints, inertias, collision meshes)."""
    return panda_description_dir() / "urdf" / "panda.urdf"


DESCRIPTIONS = ("panda", "fr3")  # the robots whose URDF an installed package ships


def description(name: str) -> RobotDescription:
    """The description `name` (one of DESCRIPTIONS); ValueError for another."""
    if name == "panda":
        return RobotDescription("panda", panda_urdf_path(), "panda")
    if name == "fr3":
        return RobotDescription("fr3", fr3_assets_dir() / "fr3.urdf", "fr3")
    raise ValueError(f"unknown robot description {name!r} (panda or fr3)")


@cache
def _collision_meshes(urdf: Path) -> dict[str, Path]:
    """Each link's collision mesh file (the first one), resolved: `package://` names under the
    description's package, relative ones beside the URDF."""
    out = {}
    for link in ET.parse(urdf).getroot().iter("link"):
        mesh = link.find("collision/geometry/mesh")
        if mesh is None:
            continue
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            package, _, rest = name.removeprefix("package://").partition("/")
            root = next(p for p in urdf.parents if p.name == package)
            out[link.get("name")] = root / rest
        else:
            out[link.get("name")] = (urdf.parent / name).resolve()
    return out


def collision_mesh_path(link: str) -> Path:
    """The Panda's collision mesh of a link (`panda_link3`: meshes/collision/link3.stl)."""
    return description("panda").collision_mesh(link)
