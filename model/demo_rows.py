"""Recorded poses, row by row, assembled into a dataset (model.dataset), as every importer does.

An importer reads the rows of one or more demonstrations (a label per row, time stamps,
positions in a declared unit, quaternions w first) and hands them here: positions are converted
to metres, quaternions that are unit up to the rounding of a text file are normalised (others
refused), each demonstration must run forward in time and gets its time from its own first row.
"""

from __future__ import annotations

import numpy as np

from model.dataset import UNITS, DatasetError, DemoDataset

QUATERNION_SLACK = 0.01  # |norm - 1| up to this is rounding (normalised); beyond, the row is bad
MIN_ROWS = 2  # rows a demonstration needs at the least


def unit_length(unit: str, source: str) -> float:
    """The length in metres of a position unit ("m", "cm" or "mm")."""
    if unit not in UNITS:
        raise DatasetError(f"{source}: unit {unit!r} is not one of {', '.join(UNITS)}")
    return UNITS[unit]


def assemble(
    labels: list, time: np.ndarray, position: np.ndarray, orientation: np.ndarray,
    unit: str, source: str, where: list[str] | None = None, group: np.ndarray | None = None,
) -> DemoDataset:  # fmt: skip
    """The dataset of rows (N each): demonstration `labels` (any hashable; demos numbered in
    the order they first appear), `time` (s), `position` (N, P) in `unit`, `orientation` (N, Q)
    w first, optional `group` (N,) int, constant within a demonstration. `where`: how a message
    names each row (its line of a file, say); DatasetError (one line, naming `source`) for a bad
    row or demonstration."""
    where = where if where is not None else [f"row {k}" for k in range(len(labels))]
    if len(labels) == 0:
        raise DatasetError(f"{source}: no poses in it")
    norm = np.linalg.norm(orientation, axis=1)
    bad = np.flatnonzero(~(np.abs(norm - 1.0) <= QUATERNION_SLACK))
    if len(bad):
        k = int(bad[0])
        raise DatasetError(f"{source}: {where[k]}: the quaternion has norm {norm[k]:.4g}, not 1 "
                           "(is the quaternion order right?)")  # fmt: skip
    index: dict = {}
    demo = np.array([index.setdefault(label, len(index)) for label in labels], dtype=np.int64)
    rows = [np.flatnonzero(demo == d) for d in range(len(index))]
    t = np.array(time, dtype=float)
    for d, r in enumerate(rows):
        name = list(index)[d]
        if len(r) < MIN_ROWS:
            raise DatasetError(f"{source}: demo {name!r} has {len(r)} pose; at least {MIN_ROWS}")
        back = np.flatnonzero(np.diff(t[r]) < 0)
        if len(back):
            k = int(r[back[0] + 1])
            raise DatasetError(f"{source}: {where[k]}: time goes backwards in demo {name!r} "
                               f"({t[k]:g} s after {t[r[back[0]]]:g} s)")  # fmt: skip
        if group is not None and len(np.unique(group[r])) > 1:
            raise DatasetError(f"{source}: demo {name!r} has rows of several groups")
        t[r] -= t[r[0]]
    order = np.concatenate(rows)  # each demonstration's rows together, in demo order
    ds = DemoDataset(
        position=np.asarray(position, dtype=float)[order] * unit_length(unit, source),
        orientation=(orientation / norm[:, None])[order],
        demo=demo[order],
        time=t[order],
        group=None if group is None else np.asarray(group, dtype=np.int64)[order],
    )
    return ds.validate(source)
