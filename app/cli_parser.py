"""The argument parser every CLI of geoskill uses: its errors are one line and exit code 2."""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

EXIT_BAD_INPUT = 2
OPTION = re.compile(r"--?[A-Za-z][\w-]*(=|$)")  # an option name, not a value such as -0.3,0.1


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors ("PROG: error: ...") and exit code EXIT_BAD_INPUT."""

    def error(self, message: str) -> None:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def output_problem(arg: str, path: Path, suffix: str | None = None, folder: bool = False) -> str:
    """Why `path` (given as `arg`) cannot be written, or "": a wrong suffix, a file where a
    folder is wanted or the reverse, a folder that is not empty (its old files would mix with
    the new run's), a parent that is a file or not writable."""
    if suffix is not None and path.suffix != suffix:
        return f"{arg}: {path}: must end in {suffix}"
    if path.exists() and path.is_dir() != folder:
        return f"{arg}: {path}: is {'a file' if folder else 'a directory'}"
    if folder and path.is_dir() and any(path.iterdir()):
        return f"{arg}: {path}: is not empty (give a new or empty folder)"
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"{arg}: {path}: {parent} is not a directory"
            if not os.access(parent, os.W_OK | os.X_OK):
                return f"{arg}: {path}: {parent} is not writable"
            break
    return ""


def attach_values(argv: list[str], options: tuple[str, ...]) -> list[str]:
    """`--opt -0.3,0.1` as `--opt=-0.3,0.1` for each option of `options`: argparse takes a value
    that starts with '-' and is not one plain number for an option ("expected one argument").
    A next word that looks like an option name (`--goal`) is left alone: the value is missing."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in options and i + 1 < len(argv) and not OPTION.match(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out
