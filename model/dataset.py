"""The demonstration dataset format (docs/design.md section 2) and its checked load/save.

`.npz` keys: `position` (N,P) float, `orientation` (N,Q) unit rows, `demo` (N,) int demo index,
`time` (N,) seconds from each demo's start, optional `group` (N,) int (mode of a multi-mode task),
optional `position_unit` (a string: "m", the default, "cm" or "mm"). P=3, Q=4 (w,x,y,z) for the
robot; P=2, Q=3 for the toy. Quaternion signs are kept as recorded. Positions are metres once
loaded (SI everywhere): a file in centimetres or millimetres is converted as it is read, so it
trains and plans as the same data written in metres (to the conversion's last bit).
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from model.atomic_file import atomic_target

REQUIRED = ("position", "orientation", "demo", "time")
UNIT_TOL = 1e-3
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}  # a position unit and its length in metres


class DatasetError(ValueError):
    """A dataset file is unusable; the message names the file, the key and the reason."""


@dataclass(frozen=True)
class DemoDataset:
    position: np.ndarray  # (N, P)
    orientation: np.ndarray  # (N, Q) unit rows
    demo: np.ndarray  # (N,) int
    time: np.ndarray  # (N,) s
    group: np.ndarray | None = None  # (N,) int

    @property
    def n_demos(self) -> int:
        return len(np.unique(self.demo))

    def demo_slices(self) -> list[np.ndarray]:
        """Row indices of each demo, in demo order."""
        return [np.flatnonzero(self.demo == d) for d in np.unique(self.demo)]

    def validate(self, source: str = "dataset") -> DemoDataset:
        """Raise DatasetError on wrong shapes, non-finite values or non-unit quaternions."""
        n = len(self.demo)
        arrays = {"position": self.position, "orientation": self.orientation, "time": self.time}
        for key, arr in arrays.items():
            if arr.ndim not in (1, 2) or len(arr) != n:
                raise DatasetError(f"{source}: {key}: expected {n} rows, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise DatasetError(f"{source}: {key}: contains NaN or inf")
        if self.position.ndim != 2 or self.orientation.ndim != 2:
            raise DatasetError(f"{source}: position and orientation must be 2-D arrays")
        if self.time.ndim != 1:
            raise DatasetError(f"{source}: time: expected a 1-D array, got shape {self.time.shape}")
        if n == 0:
            raise DatasetError(f"{source}: demo: the dataset is empty")
        norms = np.linalg.norm(self.orientation, axis=1)
        bad = np.flatnonzero(np.abs(norms - 1.0) > UNIT_TOL)
        if len(bad):
            raise DatasetError(
                f"{source}: orientation: row {bad[0]} is not unit length (norm {norms[bad[0]]:.4f})"
            )
        if self.group is not None and len(self.group) != n:
            raise DatasetError(f"{source}: group: expected {n} rows, got {len(self.group)}")
        return self


def _read_array(f, key: str, integer: bool, source: Path) -> np.ndarray:
    """One array of the file: real numbers (`integer`: whole numbers, one per row)."""
    a = np.asarray(f[key])
    if a.dtype.kind not in "iuf":
        raise DatasetError(f"{source}: {key}: expected real numbers, got dtype {a.dtype}")
    if not integer:
        return a.astype(float)
    if a.ndim != 1:
        raise DatasetError(f"{source}: {key}: expected a 1-D array, got shape {a.shape}")
    if a.dtype.kind == "f" and not np.all(np.isfinite(a) & (a == np.round(a))):
        raise DatasetError(f"{source}: {key}: expected whole numbers (an index per row)")
    return a.astype(np.int64)


def _read_unit(f, source: Path) -> float:
    """The length in metres of the file's `position_unit` (1 without one)."""
    if "position_unit" not in f.files:
        return 1.0
    a = np.asarray(f["position_unit"])
    unit = None
    if a.ndim == 0 and a.dtype.kind in "US":
        item = a.item()
        unit = item.decode("ascii", "replace") if isinstance(item, bytes) else str(item)
    if unit not in UNITS:
        shown = unit if unit is not None else f"an array of dtype {a.dtype}"
        raise DatasetError(f"{source}: position_unit: {shown!r} is not one of {', '.join(UNITS)}")
    return UNITS[unit]


def load_dataset(path: Path | str) -> DemoDataset:
    """Read and check a dataset file; positions in metres (the file's `position_unit`)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            if not hasattr(f, "files"):  # a bare .npy array, not an archive of named arrays
                raise DatasetError(f"{path}: not a .npz dataset (a single array)")
            missing = [k for k in REQUIRED if k not in f.files]
            if missing:
                raise DatasetError(f"{path}: {missing[0]}: missing key")
            ds = DemoDataset(
                position=_read_array(f, "position", False, path) * _read_unit(f, path),
                orientation=_read_array(f, "orientation", False, path),
                demo=_read_array(f, "demo", True, path),
                time=_read_array(f, "time", False, path),
                group=_read_array(f, "group", True, path) if "group" in f.files else None,
            )
    except FileNotFoundError:
        raise DatasetError(f"{path}: file not found") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(f"{path}: not a readable .npz dataset ({exc})") from None
    return ds.validate(str(path))


def save_dataset(path: Path | str, ds: DemoDataset) -> None:
    """Write atomically (temporary file, then rename): never a half-written dataset. Positions
    are written in metres (`position_unit` "m")."""
    path = Path(path)
    ds.validate(str(path))
    arrays = {
        "position": ds.position, "orientation": ds.orientation,
        "demo": ds.demo.astype(np.int64), "time": ds.time, "position_unit": np.array("m"),
    }  # fmt: skip
    if ds.group is not None:
        arrays["group"] = ds.group.astype(np.int64)
    with atomic_target(path, suffix=".npz") as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
