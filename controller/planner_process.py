"""The re-planner in its own process (DESIGN.md section 7): the control loop never waits for it.

The control side sends a request (the id of the path it tracks, the command's arc length and
speed on it, the obstacles' centres and radii) through a pipe of small arrays and polls for the
answer between control steps; at most one request is in flight. The answer itself (a pickled
PlanAnswer, some 60 kB) is written into a shared memory block mapped before the fork and only its
size goes through the pipe: reading 60 kB from a socket inside a control step cost 160-200 us,
from the shared block it is one copy (a larger answer goes through the pipe). The planner side
joins each new geodesic onto the path the request names (controller.replanner), so an answer is
usable as long as the command has not yet passed the join pose; a later one is counted as late
and dropped, and the controller keeps tracking the path it has.
"""

from __future__ import annotations

import gc
import mmap
import multiprocessing as mp
import os
import pickle
import signal
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection

import numpy as np
from threadpoolctl import threadpool_limits

from controller.interface import ObstacleState
from controller.pose_path import PosePath
from controller.replanner import Replanner


@dataclass
class PlanAnswer:
    """A new path (or None) for the path `based_on`, starting at its arc length `start_s` (the
    request's command) and joining it at `join_s`."""

    path_id: int
    based_on: int
    start_s: float
    join_s: float
    path: PosePath | None
    ms: float  # wall time of the plan
    latent: np.ndarray | None = None  # (N, 2) the geodesic's latent curve
    goal: np.ndarray | None = None  # a new leg's goal (request_leg): its path starts at rest


ANSWER_BYTES = 4 << 20  # the shared block for answers (a 200-sample path pickles to ~60 kB)


def _send(conn: Connection, block: mmap.mmap, answer: PlanAnswer) -> None:
    """An answer into the shared block (its size through the pipe), or all through the pipe."""
    data = pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL)
    if len(data) <= len(block):
        block[: len(data)] = data
        conn.send(("block", len(data)))
    else:
        conn.send(("pipe", answer))


def _serve(conn: Connection, block: mmap.mmap, replanner: Replanner, cpu: int | None) -> None:
    """The planner process: answer requests until "stop" (or the pipe closes)."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    # one thread each: BLAS or OpenMP workers on the planner's one core only preempt each other
    # (measured: replans 4x slower pinned with OpenBLAS's default two threads)
    threadpool_limits(limits=1)
    # the objects inherited from the control process (torch, the models, ...) never become
    # garbage here: out of the collector's sight, its full collections stay short
    gc.freeze()
    replanner.warm_up()
    paths: dict[int, PosePath] = {0: replanner.path} if replanner.path is not None else {}
    next_id = 1
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg[0] == "stop":
            conn.send(("stats", replanner.stats))
            return
        if msg[0] == "leg":
            _, based_on, s, goal, start, position, radius = msg
            t0 = time.perf_counter()
            z = np.zeros_like(position)
            replanner.goal = goal
            try:
                new = replanner.first_path(start, ObstacleState(position, z, z.copy(), radius))
            except Exception:  # no path from here now (obstacles?): the loop asks again later
                replanner.stats.failed += 1
                new = None
            ms = (time.perf_counter() - t0) * 1e3
            if new is None:
                _send(conn, block, PlanAnswer(-1, based_on, s, np.inf, None, ms, None, goal))
                continue
            paths = {next_id: new}
            latent = replanner.geodesic.latent if replanner.geodesic is not None else None
            _send(conn, block, PlanAnswer(next_id, based_on, s, np.inf, new, ms, latent, goal))
            next_id += 1
            continue
        _, based_on, s, s_dot, position, radius, delay = msg
        t0 = time.perf_counter()
        replanner.path = paths.get(based_on)
        join = replanner.join_at(s, s_dot)
        z = np.zeros_like(position)
        try:
            new = replanner.replan(s, s_dot, ObstacleState(position, z, z.copy(), radius))
        except Exception:  # a fault in one plan must not end the planner
            replanner.stats.failed += 1
            new = None
        if delay > 0.0:  # fault injection (sim.faults): the answer comes this much later
            time.sleep(delay)
        ms = (time.perf_counter() - t0) * 1e3
        if new is None:
            _send(conn, block, PlanAnswer(-1, based_on, s, join, None, ms))
            continue
        paths = {based_on: paths[based_on], next_id: new}  # the tracked one and the new one
        latent = replanner.geodesic.latent if replanner.geodesic is not None else None
        _send(conn, block, PlanAnswer(next_id, based_on, s, join, new, ms, latent))
        next_id += 1


class PlannerProcess:
    """Control-side handle of the planner process (forked with the planner already built)."""

    def __init__(self, replanner: Replanner, cpu: int | None = None) -> None:
        ctx = mp.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._block = mmap.mmap(-1, ANSWER_BYTES)  # anonymous, shared with the forked child
        self._proc = ctx.Process(target=_serve, args=(child, self._block, replanner, cpu),
                                 daemon=True)  # fmt: skip
        self._proc.start()
        child.close()
        self.tracking = 0  # id of the path the controller follows (0: the first path)
        self.in_flight = False
        self.sent_at = 0.0
        self.late = 0  # answers that came after the command passed their join pose
        self.switched: PlanAnswer | None = None  # the last answer switched in
        self.answers = 0  # answers received (usable or not)
        self.died = False  # the process ended (or its pipe broke): no more re-plans

    def request(
        self,
        s: float,
        s_dot: float,
        obstacles: ObstacleState,
        based_on: int | None = None,
        delay: float = 0.0,
    ) -> None:
        """Ask for a re-plan from the command at arc length s of the tracked path (or of the
        path `based_on`: an answer read but not yet switched in); `delay`: fault injection, the
        planner answers that many seconds later."""
        if self.died:
            return
        path_id = self.tracking if based_on is None else based_on
        try:
            self._conn.send(("plan", path_id, s, s_dot, obstacles.position.copy(),
                             obstacles.radius.copy(), float(delay)))  # fmt: skip
        except OSError:  # BrokenPipeError among them: the process is gone
            self.died = True
            return
        self.in_flight = True
        self.sent_at = time.perf_counter()

    def request_leg(
        self, s: float, goal: np.ndarray, start: np.ndarray, obstacles: ObstacleState
    ) -> None:
        """Ask for the first path of a new leg, from the pose `start` (the command at rest, at
        arc length s of the tracked path) to `goal`."""
        if self.died:
            return
        try:
            self._conn.send(("leg", self.tracking, s, np.asarray(goal, dtype=float),
                             np.asarray(start, dtype=float), obstacles.position.copy(),
                             obstacles.radius.copy()))  # fmt: skip
        except OSError:
            self.died = True
            return
        self.in_flight = True
        self.sent_at = time.perf_counter()

    def poll(self, s_now: float) -> PlanAnswer | None:
        """The answer if one has arrived and is still usable (a path, for the path tracked, and
        the command at s_now has not passed its join pose), else None. Never blocks. The caller
        switches a usable answer in with `accept`."""
        try:
            if not self.in_flight or not self._conn.poll():
                return None
            how, value = self._conn.recv()
        except (EOFError, OSError):  # the process is gone: the controller keeps its path
            self.died, self.in_flight = True, False
            return None
        # unpickled straight from the block (the arrays are copied out of it); the child
        # writes the block again only after the next request, sent after this returns
        ans: PlanAnswer = pickle.loads(self._block[:value]) if how == "block" else value
        self.in_flight = False
        self.answers += 1
        if ans.path is None or ans.based_on != self.tracking:
            return None
        if s_now >= ans.join_s:
            self.late += 1
            return None
        return ans

    def accept(self, ans: PlanAnswer) -> None:
        """The controller follows `ans.path` from now on (later requests are based on it)."""
        self.tracking = ans.path_id
        self.switched = ans

    def close(self) -> object:
        """Stop the process; returns its ReplanStats (None if it had died)."""
        stats = None
        try:
            while self.in_flight and self._conn.poll(1.0):
                self._conn.recv()
                self.in_flight = False
            self._conn.send(("stop",))
            if self._conn.poll(2.0):
                _, stats = self._conn.recv()
        except (EOFError, OSError, BrokenPipeError):
            pass
        self._proc.join(timeout=2.0)
        if self._proc.is_alive():
            self._proc.kill()
        self._block.close()
        return stats

    @property
    def pid(self) -> int | None:
        return self._proc.pid

    @property
    def alive(self) -> bool:
        return self._proc.is_alive()

    def check_alive(self) -> bool:
        """Whether the process still runs (a waitpid, some microseconds); marks it died if
        not, so that a death between requests is seen too."""
        if not self.died and not self._proc.is_alive():
            self.died, self.in_flight = True, False
        return not self.died

    def kill(self) -> None:
        """Fault injection: SIGKILL the planner process (nothing is sent or cleaned up)."""
        if self._proc.pid is not None and self._proc.is_alive():
            os.kill(self._proc.pid, signal.SIGKILL)
