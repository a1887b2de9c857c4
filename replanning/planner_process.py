"""The re-planner in its own process (docs/design.md 7): the control loop never waits for it.

The control side writes a request (the id of the path it tracks, the command's arc length and
speed on it, the obstacles' centres and radii) into a small shared control block and bumps a
counter; the planner process, waiting on its own core, sees it, plans, packs its PlanAnswer
into one flat float array (replanning.answer_packing, some 60 kB) in one of two shared answer
blocks, writes the answer's few numbers (its path id, the path it is based on, its start and
join arc lengths) into the control block and bumps the answer counter, which the loop reads
between control steps. Both blocks are mapped before the fork; at most one request is in flight.
From the numbers alone (`peek`) the loop can ask for the next plan at once and read the answer
(`fetch`) a cycle or two later, when it has the time: the planner works meanwhile, and the next
answer goes into the other block.
No system call on the control side: through a pipe, the request cost 117 us and the poll 17 us a
step inside the loop (a wake-up of the other core on this VM), reading the answer from a socket
160-200 us. The planner side joins each new geodesic onto the path the request names
(replanning.replanner), so an answer is usable as long as the command has not yet passed the join
pose; a later one is counted as late and dropped, and the controller keeps tracking the path it
has. The process's death is seen by `check_alive` (a waitpid), which the loop calls now and then.
"""

from __future__ import annotations

import gc
import mmap
import multiprocessing as mp
import os
import pickle
import signal
import time
from multiprocessing.connection import Connection
from typing import NamedTuple

import numpy as np
from threadpoolctl import threadpool_limits

from controller.pose_path import PosePath
from geometry.spheres import Spheres
from replanning.answer_packing import PlanAnswer, pack_answer, unpack_answer
from replanning.replanner import Replanner


class AnswerNote(NamedTuple):
    """An answer's numbers, in the control block beside it: enough to ask for the next plan
    based on it before it is read."""

    seq: int  # the answer's number (its block: seq % 2)
    path_id: int  # -1: no path; -2: not a PlanAnswer
    based_on: int
    start_s: float
    join_s: float
    piped: bool  # too large for a block: sent through the pipe
    size: int  # bytes in the block
    packed: bool  # a PlanAnswer packed as floats (replanning.answer_packing), else pickled


ANSWER_BYTES = 2 << 20  # each of the two answer blocks (a 200-sample path packs into ~60 kB)
MAX_OBSTACLES = 64  # the request's room for obstacle centres and radii
POLL_S = 0.0002  # the planner process looks at the request counter this often when idle
# the shared control block: int64 counters, then float64 request fields. The
# ints: _ANS_HOW: how the answer was sent (_PICKLED, _PIPED, _PACKED); _ANS_ID: the answer's
# path id (-1: no path, -2: not a PlanAnswer)
_REQ_SEQ, _ANS_SEQ, _ANS_SIZE, _ANS_HOW, _ANS_ID, _ANS_BASED = range(6)
_ANS_START, _ANS_JOIN = 0, 1  # the answer's floats
_KIND, _BASED_ON, _S, _S_DOT, _DELAY, _COUNT = range(6)  # floats, then goal, start, centres,
# radii, velocities
_GOAL, _START = slice(6, 13), slice(13, 20)
_CENTRES = slice(20, 20 + 3 * MAX_OBSTACLES)
_RADII = slice(_CENTRES.stop, _CENTRES.stop + MAX_OBSTACLES)
_VELOCITIES = slice(_RADII.stop, _RADII.stop + 3 * MAX_OBSTACLES)
_PLAN, _LEG, _STOP = 1.0, 2.0, 3.0
_PICKLED, _PIPED, _PACKED = 0, 1, 2  # how an answer was sent (_ANS_HOW)
_INTS = 8
_ANS_FLOATS = 2


class _Shared:
    """The control block (counters, the current request and the last answer's numbers) and the
    two answer blocks, all mapped before the fork, so that asking and answering need no system
    call: the control side writes a request's fields and then bumps the request counter; the
    planner side, waiting on its own core, sees the counter change; answer k goes into block
    k % 2, its numbers and then the answer counter into the control block. (Plain stores, in
    order: x86's memory model keeps them so.)"""

    def __init__(self) -> None:
        n_ints, n_answer = _INTS, _ANS_FLOATS
        self.control = mmap.mmap(-1, 8 * (n_ints + n_answer + _VELOCITIES.stop))
        self.ints = np.ndarray((n_ints,), np.int64, buffer=self.control)
        self.answer = np.ndarray((n_answer,), np.float64, buffer=self.control, offset=8 * n_ints)
        self.floats = np.ndarray((_VELOCITIES.stop,), np.float64, buffer=self.control,
                                 offset=8 * (n_ints + n_answer))  # fmt: skip
        self.blocks = (mmap.mmap(-1, ANSWER_BYTES), mmap.mmap(-1, ANSWER_BYTES))

    def close(self) -> None:
        del self.ints, self.answer, self.floats
        self.control.close()
        for b in self.blocks:
            b.close()


def _send(conn: Connection, sh: _Shared, answer: object) -> None:
    """An answer into the answer block of its number (a PlanAnswer packed as floats, anything
    else pickled; too large for the block: through the pipe), its numbers and size, and then
    the answer counter, into the control block."""
    seq = int(sh.ints[_ANS_SEQ]) + 1
    block = sh.blocks[seq % 2]
    if isinstance(answer, PlanAnswer):
        data: np.ndarray | bytes = pack_answer(answer)
        sh.ints[_ANS_ID] = answer.path_id if answer.path is not None else -1
        sh.ints[_ANS_BASED] = answer.based_on
        sh.answer[_ANS_START], sh.answer[_ANS_JOIN] = answer.start_s, answer.join_s
        how = _PACKED
    else:
        data = pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL)
        sh.ints[_ANS_ID] = -2
        how = _PICKLED
    size = memoryview(data).nbytes
    if size > len(block):
        how = _PIPED
    else:
        block[:size] = data  # the float array's bytes, or the pickle's
    sh.ints[_ANS_SIZE] = size
    sh.ints[_ANS_HOW] = how
    sh.ints[_ANS_SEQ] = seq
    if how == _PIPED:
        conn.send(answer)


def _next_request(sh: _Shared, seen: int, parent: int) -> int:
    """Wait for the request counter to pass `seen`, looking every POLL_S; -1 if the control
    process is gone. The planner sleeps between looks even on a core of its own: on this VM,
    two vCPUs both busy all the time let the control loop's core stall for 6-11 ms now and then.
    Real-time pour_dynamic, 20 s, pinned, 6 alternating pairs: largest gap between control
    cycles 3.5-5.0 ms sleeping against 6.2-10.6 ms spinning, cycles over 5 ms 1 in all against
    13, at 133-178 answers/s against 147-197 (both over the 100 asked). (Earlier, when a re-plan
    took twice as long, spinning had given more answers: 97/s against 86.)"""
    n = 0
    while sh.ints[_REQ_SEQ] == seen:
        n += 1
        time.sleep(POLL_S)
        if n % (1 << 8) == 0 and os.getppid() != parent:
            return -1
    return int(sh.ints[_REQ_SEQ])


def _serve(conn: Connection, sh: _Shared, replanner: Replanner, cpu: int | None,
           parent: int) -> None:  # fmt: skip
    """The planner process: answer requests until a stop (or the control process is gone)."""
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
    next_id, seen = 1, 0  # 0: the counter at the fork (a request may come during the warm-up)
    while True:
        seen = _next_request(sh, seen, parent)
        if seen < 0:
            return
        f = sh.floats.copy()  # the request, before the control side can write the next one
        kind, based_on, s, s_dot, delay = f[_KIND], int(f[_BASED_ON]), f[_S], f[_S_DOT], f[_DELAY]
        k = int(f[_COUNT])
        position, radius = f[_CENTRES][: 3 * k].reshape(k, 3), f[_RADII][:k]
        velocity = f[_VELOCITIES][: 3 * k].reshape(k, 3)
        obstacles = Spheres(position, velocity, np.zeros_like(position), radius)
        if kind == _STOP:
            _send(conn, sh, replanner.stats)
            return
        t0 = time.perf_counter()
        goal, join = None, np.inf
        try:
            if kind == _LEG:
                goal = f[_GOAL].copy()
                replanner.goal = goal
                new = replanner.first_path(f[_START].copy(), obstacles)
            else:
                replanner.path = paths.get(based_on)
                join = replanner.join_at(s, s_dot)
                new = replanner.replan(s, s_dot, obstacles)
        except Exception:  # a fault in one plan (or no leg from here now) must not end it
            replanner.stats.failed += 1
            new = None
        if delay > 0.0:  # fault injection (sim.faults): the answer comes this much later
            time.sleep(delay)
        ms = (time.perf_counter() - t0) * 1e3
        if new is None:
            _send(conn, sh, PlanAnswer(-1, based_on, s, join, None, ms, None, goal))
            continue
        paths = {next_id: new} if goal is not None else {based_on: paths[based_on], next_id: new}
        latent = replanner.geodesic.latent if replanner.geodesic is not None else None
        _send(conn, sh, PlanAnswer(next_id, based_on, s, join, new, ms, latent, goal))
        next_id += 1


class PlannerProcess:
    """Control-side handle of the planner process (forked with the planner already built)."""

    def __init__(self, replanner: Replanner, cpu: int | None = None) -> None:
        ctx = mp.get_context("fork")
        self._conn, child = ctx.Pipe()  # only for an answer too large for the shared block
        self._limits = replanner.limits  # the answers' paths are built with them
        self._sh = _Shared()
        self._proc = ctx.Process(target=_serve, daemon=True,
                                 args=(child, self._sh, replanner, cpu, os.getpid()))  # fmt: skip
        self._proc.start()
        child.close()
        self._answers_seen = 0
        self._unread: set[int] = set()  # usable answers peeked at and not yet fetched
        self.tracking = 0  # id of the path the controller follows (0: the first path)
        self.in_flight = False
        self.sent_at = 0.0
        self.late = 0  # answers that came after the command passed their join pose
        self.switched: PlanAnswer | None = None  # the last answer switched in
        self.answers = 0  # answers received (usable or not)
        self.died = False  # the process ended: no more re-plans

    def _ask(self, kind: float, based_on: int, s: float, obstacles: Spheres,
             s_dot: float = 0.0, delay: float = 0.0, goal=None, start=None) -> None:  # fmt: skip
        """Write a request into the control block and bump its counter (no system call).
        Refused while two peeked answers are unread: the planner could then write the older
        one's block (there are two) while it is still to be read."""
        if self.died:
            return
        if len(self._unread) > 1:
            raise RuntimeError("planner process: fetch the older answer before asking again")
        k = len(obstacles)
        if k > MAX_OBSTACLES:
            raise ValueError(f"the planner process takes at most {MAX_OBSTACLES} obstacles")
        f = self._sh.floats
        f[_KIND], f[_BASED_ON], f[_S], f[_S_DOT], f[_DELAY], f[_COUNT] = (
            kind, based_on, s, s_dot, delay, k)  # fmt: skip
        f[_CENTRES][: 3 * k] = obstacles.position.ravel()
        f[_RADII][:k] = obstacles.radius
        f[_VELOCITIES][: 3 * k] = obstacles.velocity.ravel()
        if goal is not None:
            f[_GOAL], f[_START] = goal, start
        self._sh.ints[_REQ_SEQ] += 1
        self.in_flight = True
        self.sent_at = time.perf_counter()

    def request(
        self,
        s: float,
        s_dot: float,
        obstacles: Spheres,
        based_on: int | None = None,
        delay: float = 0.0,
    ) -> None:
        """Ask for a re-plan from the command at arc length s of the tracked path (or of the
        path `based_on`: an answer read but not yet switched in); `delay`: fault injection, the
        planner answers that many seconds later."""
        path_id = self.tracking if based_on is None else based_on
        self._ask(_PLAN, path_id, s, obstacles, s_dot, delay)

    def request_leg(
        self, s: float, goal: np.ndarray, start: np.ndarray, obstacles: Spheres
    ) -> None:
        """Ask for the first path of a new leg, from the pose `start` (the command at rest, at
        arc length s of the tracked path) to `goal`."""
        self._ask(_LEG, self.tracking, s, obstacles, goal=goal, start=start)

    @property
    def answer_waiting(self) -> bool:
        """Whether an answer has been written and not yet peeked at (a counter read)."""
        return self.in_flight and self._sh.ints[_ANS_SEQ] != self._answers_seen

    def _arrived(self) -> AnswerNote | None:
        """The numbers of the next answer if the planner has written one (counter reads)."""
        sh = self._sh
        seq = int(sh.ints[_ANS_SEQ])
        if seq == self._answers_seen:
            return None
        self._answers_seen = seq
        ints, f = sh.ints, sh.answer
        return AnswerNote(
            seq, int(ints[_ANS_ID]), int(ints[_ANS_BASED]), float(f[_ANS_START]),
            float(f[_ANS_JOIN]), int(ints[_ANS_HOW]) == _PIPED, int(ints[_ANS_SIZE]),
            int(ints[_ANS_HOW]) == _PACKED,
        )  # fmt: skip

    def _load(self, note: AnswerNote) -> object:
        """The answer `note` tells of, from its block (copied out of it: the planner writes that
        block again two answers later) or from the pipe."""
        if note.piped:
            return self._conn.recv()
        block = self._sh.blocks[note.seq % 2]
        if note.packed:
            flat = np.ndarray((note.size // 8,), np.float64, buffer=block).copy()
            return unpack_answer(flat, self._limits)
        return pickle.loads(block[: note.size])

    def peek(self, s_now: float) -> AnswerNote | None:
        """The numbers of the answer if one has arrived and is still usable (a path, for the path
        tracked, and the command at s_now has not passed its join pose), else None: a few
        counter reads, no reading. Never blocks. A usable answer is then read with `fetch`
        (before the next `peek`; a request based on it may be sent first) and switched in with
        `accept`."""
        if not self.in_flight:
            return None
        note = self._arrived()
        if note is None:
            return None
        self.in_flight = False
        self.answers += 1
        usable = note.path_id >= 0 and note.based_on == self.tracking
        if usable and s_now >= note.join_s:
            self.late += 1
            usable = False
        if not usable:
            if note.piped:
                self.fetch(note)  # drained, so that the pipe holds only answers still to be read
            return None
        self._unread.add(note.seq)
        return note

    def fetch(self, note: AnswerNote) -> PlanAnswer | None:
        """The answer `peek` returned the numbers of (None if the process has gone)."""
        self._unread.discard(note.seq)
        try:
            ans = self._load(note)
        except (EOFError, OSError):  # the process is gone: the controller keeps its path
            self.died, self.in_flight = True, False
            return None
        return ans if isinstance(ans, PlanAnswer) else None

    def poll(self, s_now: float) -> PlanAnswer | None:
        """`peek` and `fetch` in one: the usable answer, read, or None."""
        note = self.peek(s_now)
        return None if note is None else self.fetch(note)

    def accept(self, ans: PlanAnswer) -> None:
        """The controller follows `ans.path` from now on (later requests are based on it)."""
        self.tracking = ans.path_id
        self.switched = ans

    def close(self) -> object:
        """Stop the process; returns its ReplanStats (None if it had died)."""
        stats = None
        try:
            t0 = time.perf_counter()
            while self.in_flight and not self.died and time.perf_counter() - t0 < 2.0:
                note = self._arrived()
                if note is not None:
                    self.in_flight = False
                    if note.piped:
                        self._load(note)
                elif not self._proc.is_alive():
                    break
                time.sleep(0.001)
            if not self.died and self._proc.is_alive():
                self._ask(_STOP, 0, 0.0, Spheres.empty())
                t0 = time.perf_counter()
                while time.perf_counter() - t0 < 2.0 and self._proc.is_alive():
                    note = self._arrived()
                    if note is not None:
                        stats = self._load(note)
                        break
                    time.sleep(0.001)
        except (EOFError, OSError):
            pass
        self._proc.join(timeout=2.0)
        if self._proc.is_alive():
            self._proc.kill()
        self._conn.close()
        self._sh.close()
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
