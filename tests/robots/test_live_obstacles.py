"""The live obstacle feed: spheres sent over UDP on loopback arrive in their slots; old, bad and
out-of-workspace readings are rejected by the controller's ObstacleFeed (counted, the last valid
state kept); datagrams that are not the wire format are dropped and counted."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

from controller.obstacle_feed import ObstacleFeed
from robots.live_obstacles import FAR, LiveObstacles, send_spheres

WORKSPACE = (np.array([-1.5, -1.5, -0.5]), np.array([1.5, 1.5, 2.0]))


@pytest.fixture
def live():
    feed = LiveObstacles(slots=3, max_age=0.05)
    yield feed
    feed.close()


def _wait(cond, timeout: float = 1.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < timeout, "nothing arrived"
        time.sleep(0.001)


def test_spheres_arrive_in_their_slots_and_age(live):
    send_spheres(live.address, [(0, (0.4, 0.1, 0.3), (0.0, 0.2, 0.0), 0.05),
                                (2, (0.5, -0.2, 0.2), (0.0, 0.0, 0.0), 0.03)])  # fmt: skip
    _wait(lambda: live.received == 1)
    obs, stale, seen = live.read()
    assert list(seen) == [True, False, True]
    np.testing.assert_allclose(obs.position[0], [0.4, 0.1, 0.3])
    np.testing.assert_allclose(obs.velocity[0], [0.0, 0.2, 0.0])
    np.testing.assert_allclose(obs.radius[[0, 2]], [0.05, 0.03])
    assert np.all(obs.position[1] == FAR) and not stale.any()  # slot 1: never seen
    _, stale, _ = live.read(now=time.time() + 0.1)
    assert list(stale) == [True, False, True]
    # a datagram stamped before the last one (reordered on the way) does not replace it
    send_spheres(live.address, [(0, (9.0, 9.0, 9.0), (0, 0, 0), 0.05)], stamp=time.time() - 5)
    _wait(lambda: live.received == 2)
    np.testing.assert_allclose(live.read()[0].position[0], [0.4, 0.1, 0.3])


def test_what_is_not_the_wire_format_is_dropped_and_counted(live):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for junk in (b"not json", b"{}", b'{"stamp": 1, "spheres": 3}', b"\xff\xfe",
                     b'{"stamp": Infinity, "spheres": []}', b'{"stamp": 1e999, "spheres": []}',
                     b"[" * 60000):  # fmt: skip
            s.sendto(junk, live.address)
    send_spheres(live.address, [], stamp=1e3 * time.time())  # milliseconds: a time to come
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # an id no int holds
        s.sendto(b'{"stamp": 1, "spheres": [{"id": 1e999, "position": [0, 0, 0], "radius": 1}]}',
                 live.address)  # fmt: skip
    send_spheres(live.address, [(7, (0.4, 0.0, 0.3), (0, 0, 0), 0.05),  # no slot 7
                                (1, (0.4, 0.0), (0, 0, 0), 0.05),  # two coordinates
                                (0, (0.4, 0.0, 0.3), (0, 0, 0), 0.05)])  # fmt: skip
    _wait(lambda: live.malformed == 11)
    obs, _, _ = live.read()
    assert live.received == 2 and np.all(obs.position[1] == FAR)  # the receiver still listens
    np.testing.assert_allclose(obs.position[0], [0.4, 0.0, 0.3])


def test_the_feed_rejects_stale_bad_and_distant_readings_and_keeps_the_last_valid(live):
    feed = ObstacleFeed(workspace=WORKSPACE)
    send_spheres(live.address, [(0, (0.4, 0.1, 0.3), (0, 0, 0), 0.05),
                                (1, (0.5, 0.0, 0.2), (0, 0, 0), 0.04)])  # fmt: skip
    _wait(lambda: live.received == 1)
    first = feed.accept(*live.read())
    assert feed.rejected == 0
    send_spheres(live.address, [(0, (5.0, 0.1, 0.3), (0, 0, 0), 0.05),  # outside the box
                                (1, (0.5, 0.0, 0.2), (0, 0, 0), -0.04)])  # fmt: skip
    _wait(lambda: live.received == 2)
    seen = feed.accept(*live.read())
    np.testing.assert_allclose(seen.position, first.position[:3])
    np.testing.assert_allclose(seen.radius, first.radius)
    assert feed.rejected_by == {"non_finite": 1, "outside": 1, "stale": 0}
    feed.accept(*live.read(now=time.time() + 1.0))  # the sender went quiet: the same readings
    assert feed.rejected_by == {"non_finite": 2, "outside": 2, "stale": 0}  # bad before stale
    send_spheres(live.address, [(0, (0.42, 0.1, 0.3), (0, 0, 0), 0.05)])
    _wait(lambda: live.received == 3)
    seen = feed.accept(*live.read(now=time.time() + 1.0))
    assert feed.rejected_by == {"non_finite": 3, "outside": 2, "stale": 1}  # slot 0: too old
    assert feed.rejected == 6
    np.testing.assert_allclose(seen.position[0], [0.4, 0.1, 0.3])  # the last valid one
