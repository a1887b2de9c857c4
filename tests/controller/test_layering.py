"""controller/ is the real-time step alone: importing every one of its modules, in a fresh
interpreter, loads neither the planner, the re-planning runtime, torch, MuJoCo nor the
simulation; of the learning side only the configuration helpers (model.config_io, shared by
every layer's YAML) (docs/design.md section 1)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

FORBIDDEN = ("planner", "replanning", "torch", "mujoco", "sim")
SHARED = ("model", "model.config_io")

PROBE = f"""
import importlib, pkgutil, sys
import controller
for m in pkgutil.iter_modules(controller.__path__):
    importlib.import_module("controller." + m.name)
loaded = [k for k in sys.modules if k.split(".")[0] in {FORBIDDEN!r} or
          (k.split(".")[0] == "model" and k not in {SHARED!r})]
print(",".join(sorted(loaded)))
"""


def test_the_controller_imports_no_planner_torch_or_mujoco():
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, capture_output=True, text=True,
                         check=True, timeout=120)  # fmt: skip
    assert out.stdout.strip() == "", f"controller/ loads {out.stdout.strip()}"
