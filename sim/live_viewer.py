"""MuJoCo's passive viewer on a run, where a display exists (run-controller --viewer).

The viewer window is drawn by MuJoCo's own thread; the control loop only copies the state to
it (`sync`) about 60 times a second of simulated time, outside the control step's timing."""

from __future__ import annotations

import os

SYNC_EVERY = 16  # control steps between viewer updates (about 60 Hz at 1 kHz)


def display_missing() -> str | None:
    """Why no viewer can open here (one line), or None if a display is set."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return "no display (DISPLAY and WAYLAND_DISPLAY are unset): running without the viewer"


class LiveViewer:
    """A passive viewer of a MuJoCo model and data; `step(i)` syncs it every SYNC_EVERY steps."""

    def __init__(self, model, data) -> None:
        import mujoco.viewer

        self._handle = mujoco.viewer.launch_passive(model, data)

    def step(self, i: int) -> None:
        if i % SYNC_EVERY == 0 and self._handle.is_running():
            self._handle.sync()

    def close(self) -> None:
        self._handle.close()
