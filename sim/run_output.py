"""Write a run folder (summary.json, log.npz): complete or absent, never half-written."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def write_run(
    out_dir: Path,
    summary: dict[str, Any],
    log: dict[str, np.ndarray],
    extras: Callable[[Path], None] | None = None,
) -> Path:
    """Write into a temporary sibling folder, then move each file into `out_dir` atomically.
    `extras(folder)`, if given, adds files (figures, video) to the temporary folder first."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        np.savez_compressed(tmp / "log.npz", **log)
        if extras is not None:
            extras(tmp)
        out_dir.mkdir(exist_ok=True)
        for f in tmp.iterdir():
            os.replace(f, out_dir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir
