"""Resident memory of a process, for long runs (bench/soak.py): Linux's /proc/<pid>/statm."""

from __future__ import annotations

import os

PAGE_MB = os.sysconf("SC_PAGE_SIZE") / 2**20 if hasattr(os, "sysconf") else 4096 / 2**20


def resident_mb(pid: int | str = "self") -> float:
    """Resident set size in MiB (nan where /proc is missing or the process is gone)."""
    try:
        with open(f"/proc/{pid}/statm", "rb") as f:
            return int(f.read().split()[1]) * PAGE_MB
    except (OSError, ValueError, IndexError):
        return float("nan")
