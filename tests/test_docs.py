"""The README and docs/ point at files that exist: every repository path in them (a word that
starts with one of the project's folders, e.g. controller/constraints.py, up to any placeholder
such as <name>) names a file or folder of this repository, so the guides do not rot when code
moves."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FOLDERS = ("app", "bench", "configs", "controller", "docs", "geometry", "model", "planner",
           "replanning", "robots", "sim", "tests")
PATH = re.compile(r"(?<![\w./-])((?:" + "|".join(FOLDERS) + r")/[\w./-]*)")


def repo_paths(text: str) -> set[str]:
    """The paths inside this repository that `text` names (a placeholder ends a path: the folder
    before it is checked), a trailing full stop or comma dropped."""
    return {m.rstrip(".,:;") for m in PATH.findall(text)}


def test_the_check_finds_paths_and_stops_at_placeholders():
    text = ("`controller/kernels.py`, see app/cli.py. `model/pretrained/<name>.pt`, "
            "../elsewhere/NOTES.md, a/controller/x.py")  # fmt: skip
    assert repo_paths(text) == {"controller/kernels.py", "app/cli.py", "model/pretrained/"}


@pytest.mark.parametrize("doc", DOCS, ids=[d.name for d in DOCS])
def test_every_path_in_the_docs_exists(doc):
    paths = repo_paths(doc.read_text())
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert paths, f"{doc.name}: no repository paths found (is the pattern still right?)"
    assert not missing, f"{doc.name} names paths that do not exist: {missing}"
