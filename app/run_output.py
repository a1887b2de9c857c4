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


# What a run records of the wall clock (step and cycle times, memory): everything else in a
# lock-step run folder is a function of the scenario and the seed alone, to the byte.
WALL_CLOCK_LOG = ("step_us", "cycle_us", "replan_us", "rss_mb")
WALL_CLOCK_LOG_PREFIX = "part_us_"
WALL_CLOCK_SUMMARY = {
    "": ("wall_time_s",),
    "control": ("step_us_p50", "step_us_p99", "step_us_max", "deadline_misses"),
    "planner": ("replan_ms_p50", "replan_ms_p99", "replan_ms_max"),
}


def without_wall_clock(summary: dict[str, Any], log: dict[str, np.ndarray]) -> tuple[dict, dict]:
    """(summary, log) of a run with its wall-clock fields left out (copies)."""
    s = json.loads(json.dumps(summary))
    for section, keys in WALL_CLOCK_SUMMARY.items():
        part = s if section == "" else s.get(section, {})
        for k in keys:
            part.pop(k, None)
    kept = {k: v for k, v in log.items()
            if k not in WALL_CLOCK_LOG and not k.startswith(WALL_CLOCK_LOG_PREFIX)}  # fmt: skip
    return s, kept
