"""Obstacles from outside: spheres that a perception process sends over UDP, as the control loop
reads them.

Wire format: one UTF-8 JSON object per datagram (at most 64 kB), any number a second; each holds
the spheres seen at one instant:

    {"stamp": 1766590000.125,
     "spheres": [{"id": 0, "position": [0.45, -0.1, 0.3], "velocity": [0.0, 0.2, 0.0],
                  "radius": 0.05}, ...]}

- `stamp`: when the spheres were seen, seconds since the UNIX epoch on the sender's clock, which
  must agree with the control PC's (the same machine, or chrony or PTP between the two);
- `id`: the sphere's slot, 0 to slots - 1, kept from one datagram to the next for the same sphere;
- `position` (m, in the robot's base frame, the controller's world), `velocity` (m/s, optional:
  zero) and `radius` (m).

A sphere keeps its last reading until a newer one of its id arrives. The loop reads every slot at
once (`read`): a slot never seen is far away and at rest; one whose reading is older than
`max_age` is marked stale, and the controller's ObstacleFeed, given that and the workspace box,
rejects stale, non-finite and out-of-workspace readings (counted) and keeps the last valid state
in their place. A datagram that is not such an object, or a sphere with a bad id, is dropped and
counted in `malformed`, as is one stamped with no finite time or more than AHEAD_S ahead of the
control PC's clock. Received on a thread of its own: the 1 kHz loop only copies arrays.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from geometry.spheres import Spheres

FAR = 1e3  # m: where a slot that has never been seen is (beyond any influence distance)
# m: the box (robot base frame) a perceived sphere's centre must lie in: a Franka reaches 0.86 m
WORKSPACE = (np.array([-1.5, -1.5, -0.5]), np.array([1.5, 1.5, 2.0]))
MAX_DATAGRAM = 65536
AHEAD_S = 1.0  # s: a stamp further ahead of this machine's clock is no time (e.g. milliseconds)


class LiveObstacles:
    """Listens on a UDP address for spheres (module docstring) and holds the latest of each."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, slots: int = 4,
                 max_age: float = 0.1) -> None:  # fmt: skip
        """port 0: any free one (`address` says which); max_age: s after which a reading is
        stale."""
        if slots < 1:
            raise ValueError(f"obstacle slots must be at least 1 (got {slots})")
        self.slots, self.max_age = int(slots), float(max_age)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
        except OSError as exc:
            self._sock.close()
            raise ValueError(f"cannot listen on {host}:{port} ({exc})") from None
        self._sock.settimeout(0.1)
        self.address: tuple[str, int] = self._sock.getsockname()
        self._position = np.full((slots, 3), FAR)
        self._velocity = np.zeros((slots, 3))
        self._radius = np.full(slots, 1e-3)
        self._stamp = np.full(slots, -np.inf)  # -inf: never seen
        self._lock = threading.Lock()
        self.received = 0
        self.malformed = 0
        self._running = True
        self._thread = threading.Thread(target=self._receive, daemon=True)
        self._thread.start()

    def _receive(self) -> None:
        while self._running:
            try:
                data = self._sock.recv(MAX_DATAGRAM)
            except TimeoutError:
                continue
            except OSError:
                return  # closed
            self._take(data)

    def _take(self, data: bytes) -> None:
        """One datagram's spheres into their slots (a bad datagram or sphere counted)."""
        try:
            msg = json.loads(data)
            stamp = float(msg["stamp"])
            spheres = msg["spheres"]
            if not isinstance(spheres, list):
                raise TypeError("spheres is not a list")
            if not (math.isfinite(stamp) and stamp <= time.time() + AHEAD_S):
                raise ValueError("no time, or a time to come")
        except (ValueError, KeyError, TypeError, OverflowError, RecursionError):
            self.malformed += 1
            return
        self.received += 1
        for sp in spheres:
            try:
                k = int(sp["id"])
                position = np.array(sp["position"], dtype=float).reshape(3)
                velocity = np.array(sp.get("velocity", (0.0, 0.0, 0.0)), dtype=float).reshape(3)
                radius = float(sp["radius"])
                if not 0 <= k < self.slots:
                    raise ValueError(f"id {k} outside 0..{self.slots - 1}")
            except (ValueError, KeyError, TypeError, AttributeError, OverflowError):
                self.malformed += 1
                continue
            with self._lock:
                if stamp >= self._stamp[k]:  # a reordered, older datagram does not win
                    self._position[k], self._velocity[k] = position, velocity
                    self._radius[k], self._stamp[k] = radius, stamp

    def read(self, now: float | None = None) -> tuple[Spheres, np.ndarray, np.ndarray]:
        """(every slot's latest sphere, (slots,) bool: stale, older than max_age at `now`, the
        UNIX time (None: this machine's clock), (slots,) bool: seen at all), as ObstacleFeed.accept
        takes them. A slot never seen is far away, and not stale."""
        now = time.time() if now is None else now
        with self._lock:
            p, v, r, stamp = (self._position.copy(), self._velocity.copy(), self._radius.copy(),
                              self._stamp.copy())  # fmt: skip
        seen = np.isfinite(stamp)
        stale = seen & (now - stamp > self.max_age)
        return Spheres(p, v, np.zeros_like(p), r), stale, seen

    def figures(self) -> dict[str, Any]:
        """summary.json's `live_obstacles`: where it listened, the datagrams taken and refused."""
        return {"address": list(self.address), "received": self.received,
                "malformed": self.malformed}  # fmt: skip

    def close(self) -> None:
        self._running = False
        self._sock.close()
        self._thread.join(1.0)


def send_spheres(
    address: tuple[str, int],
    spheres: Sequence[tuple[int, Sequence[float], Sequence[float], float]],
    stamp: float | None = None,
    sock: socket.socket | None = None,
) -> None:
    """Send one datagram of spheres (id, position, velocity, radius) to `address`, stamped now
    (time.time()) unless `stamp` is given: what a perception process does, in Python."""
    msg = {"stamp": time.time() if stamp is None else stamp,
           "spheres": [{"id": int(k), "position": [float(x) for x in p],
                        "velocity": [float(x) for x in v], "radius": float(r)}
                       for k, p, v, r in spheres]}  # fmt: skip
    own = sock is None
    sock = sock or socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.sendto(json.dumps(msg).encode(), address)
    finally:
        if own:
            sock.close()
