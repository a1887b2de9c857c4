"""The argument parser every CLI of geoskill uses: its errors are one line and exit code 2."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

EXIT_BAD_INPUT = 2


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors ("PROG: error: ...") and exit code EXIT_BAD_INPUT."""

    def error(self, message: str) -> None:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def output_problem(arg: str, path: Path, suffix: str | None = None, folder: bool = False) -> str:
    """Why `path` (given as `arg`) cannot be written, or "": a wrong suffix, a file where a
    folder is wanted or the reverse, a parent that is a file or not writable."""
    if suffix is not None and path.suffix != suffix:
        return f"{arg}: {path}: must end in {suffix}"
    if path.exists() and path.is_dir() != folder:
        return f"{arg}: {path}: is {'a file' if folder else 'a directory'}"
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"{arg}: {path}: {parent} is not a directory"
            if not os.access(parent, os.W_OK | os.X_OK):
                return f"{arg}: {path}: {parent} is not writable"
            break
    return ""
