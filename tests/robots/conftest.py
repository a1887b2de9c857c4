"""franky-sim's MuJoCo FR3 server on loopback, started for a test in a process of its own."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest

SERVER_START_S = 60.0


def start_server() -> tuple[subprocess.Popen, str]:
    """franky-sim's MuJoCo server in a process of its own, and the host it serves on."""
    command = [sys.executable, "-m", "franky_sim.run_server", "-s", "mujoco"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < SERVER_START_S:
        line = proc.stdout.readline()
        if "as the robot IP address" in line:
            # read on what it prints, so that a full pipe never stalls its 1 kHz loop
            threading.Thread(target=proc.stdout.read, daemon=True).start()
            return proc, line.split("'")[1]
        if not line and proc.poll() is not None:
            break
    proc.kill()
    raise RuntimeError("franky-sim's server did not start")


@pytest.fixture
def server() -> Iterator[tuple[subprocess.Popen, str]]:
    proc, host = start_server()
    try:
        yield proc, host
    finally:
        proc.kill()
        proc.wait(10)
