"""Demonstrations from a CSV file: a header row, then one pose per row.

Columns, in any order, named case-insensitively: `demo` (a label per demonstration: a number
or a name), `time` (s), the position `x, y, z` and the quaternion `qw, qx, qy, qz`; optional
`group` (an integer, the mode of a multi-mode task). For other dimensions the position is
`p0, p1, ...` and the orientation `q0, q1, ...`: unit vectors, w first unless the quaternion
order is declared `xyzw` (for Q = 4). Other columns are ignored; blank lines and lines starting
with `#` are skipped. Positions are in the declared unit; the dataset holds metres.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from model.dataset import DatasetError, DemoDataset
from model.demo_rows import assemble

NAMED_POSITION = ("x", "y", "z")
NAMED_QUATERNION = ("qw", "qx", "qy", "qz")
QUATERNION_ORDERS = ("wxyz", "xyzw")


def _numbered(header: list[str], prefix: str) -> list[str]:
    """`prefix`0, `prefix`1, ... as far as the header has them without a gap."""
    names = []
    while f"{prefix}{len(names)}" in header:
        names.append(f"{prefix}{len(names)}")
    return names


def _columns(header: list[str], source: str, order: str) -> tuple[list[str], list[str]]:
    """(position columns, orientation columns w first) of the header."""
    for name in ("demo", "time"):
        if name not in header:
            raise DatasetError(f"{source}: column {name!r} missing (header: {','.join(header)})")
    sets = []
    for named, prefix in ((NAMED_POSITION, "p"), (NAMED_QUATERNION, "q")):
        have = [c for c in named if c in header]
        numbered = _numbered(header, prefix)
        if have and numbered:
            raise DatasetError(f"{source}: both {','.join(named)} and {prefix}0,... columns; "
                               "give one of them")  # fmt: skip
        if have and len(have) < len(named):
            missing = next(c for c in named if c not in header)
            raise DatasetError(f"{source}: column {missing!r} missing (have {','.join(have)})")
        if not have and len(numbered) < 2:
            raise DatasetError(f"{source}: no {' '.join(named[:2])}... or {prefix}0,{prefix}1,... "
                               f"columns (header: {','.join(header)})")  # fmt: skip
        sets.append(list(named) if have else numbered)
    position, quaternion = sets
    if order == "xyzw":
        if quaternion == list(NAMED_QUATERNION):
            raise DatasetError(f"{source}: the columns qw,qx,qy,qz name their order; "
                               "--quaternion-order xyzw is for q0..q3")  # fmt: skip
        if len(quaternion) != 4:
            raise DatasetError(f"{source}: quaternion order xyzw needs 4 columns q0..q3, "
                               f"got {len(quaternion)}")  # fmt: skip
        quaternion = [quaternion[3], *quaternion[:3]]
    return position, quaternion


def read_csv_demos(paths: Path | str | list, unit: str = "m", quaternion_order: str = "wxyz"
                   ) -> DemoDataset:  # fmt: skip
    """The demonstrations of one CSV file or several (module docstring), joined in order, each
    file's demos after the last one's; DatasetError, one line naming the file (and the line
    and column), for anything it cannot use."""
    paths = [Path(p) for p in (paths if isinstance(paths, list) else [paths])]
    source = str(paths[0]) if len(paths) == 1 else f"{paths[0]} (and {len(paths) - 1} more)"
    if quaternion_order not in QUATERNION_ORDERS:
        raise DatasetError(f"{source}: quaternion order {quaternion_order!r} is not one of "
                           f"{', '.join(QUATERNION_ORDERS)}")  # fmt: skip
    files = [_rows(p, quaternion_order) for p in paths]
    first = files[0]
    for path, f in zip(paths[1:], files[1:], strict=True):
        if f[4] != first[4] or f[1].shape[1] != first[1].shape[1]:
            raise DatasetError(f"{path}: other dimensions than {paths[0]}'s")
        if (f[2] is None) != (first[2] is None):
            raise DatasetError(f"{path}: a group column where {paths[0]} has none, or the reverse")
    many = len(paths) > 1
    labels = [(k, label) if many else label for k, f in enumerate(files) for label in f[0]]
    where = [f"{p}: {w}" if many else w for p, f in zip(paths, files, strict=True) for w in f[3]]
    values = np.concatenate([f[1] for f in files])
    groups = None if first[2] is None else np.concatenate([f[2] for f in files])
    P = first[4]
    return assemble(labels, values[:, 0], values[:, 1 : 1 + P], values[:, 1 + P :], unit, source,
                    where, groups)  # fmt: skip


def _rows(path: Path, quaternion_order: str) -> tuple:
    """(demo labels, values (N, 1 + P + Q): time, position, quaternion w first, groups or None,
    where each row is ("line k"), P) of one CSV file."""
    source = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            lines = [(k, row) for k, row in enumerate(csv.reader(f), start=1)
                     if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    except FileNotFoundError:
        raise DatasetError(f"{source}: file not found") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise DatasetError(f"{source}: not a readable CSV file ({exc})") from None
    if not lines:
        raise DatasetError(f"{source}: empty (a header row and one pose per row are needed)")
    header = [c.strip().lower() for c in lines[0][1]]
    dup = next((c for c in header if header.count(c) > 1 and c), None)
    if dup is not None:
        raise DatasetError(f"{source}: column {dup!r} appears twice in the header")
    position_cols, quaternion_cols = _columns(header, source, quaternion_order)
    at = {c: header.index(c) for c in header}
    numeric = ["time", *position_cols, *quaternion_cols]
    values = np.empty((len(lines) - 1, len(numeric)))
    labels, groups, where = [], [], []
    for i, (line, row) in enumerate(lines[1:]):
        if len(row) != len(header):
            raise DatasetError(f"{source}: line {line}: {len(row)} values, the header has "
                               f"{len(header)}")  # fmt: skip
        for j, name in enumerate(numeric):
            values[i, j] = _number(row[at[name]], source, line, name)
        labels.append(row[at["demo"]].strip())
        if "group" in at:
            g = _number(row[at["group"]], source, line, "group")
            if g != round(g):
                raise DatasetError(f"{source}: line {line}, column 'group': a whole number "
                                   f"is needed (got {row[at['group']].strip()!r})")  # fmt: skip
            groups.append(int(g))
        where.append(f"line {line}")
    return labels, values, np.array(groups) if "group" in at else None, where, len(position_cols)


def _number(text: str, source: str, line: int, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise DatasetError(f"{source}: line {line}, column {column!r}: {text.strip()!r} is not "
                           "a number") from None  # fmt: skip
    if not np.isfinite(v):
        raise DatasetError(f"{source}: line {line}, column {column!r}: {text.strip()!r} is not "
                           "finite")  # fmt: skip
    return v
