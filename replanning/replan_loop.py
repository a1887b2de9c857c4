"""How the control loop gets its re-plans: synchronously every `steps` control steps (lock-step,
deterministic) or from the planner process (real time, never waiting). Either way a re-plan is
asked for only while the obstacles move, and a new path is switched in with `set_path`, which
continues the timing from the current command."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from controller.controller import CartesianController
from geometry.spheres import Spheres
from planner.geodesic import PlanningError
from replanning.planner_process import AnswerNote, PlanAnswer, PlannerProcess
from replanning.replanner import Replanner, ReplanStats

# what reading an answer (copying its packed floats out and rebuilding its path) and switching
# it in (projecting the command onto it) usually cost inside the loop, microseconds (measured on
# the pour paths, p50 / p90: 57 / 77 and 97 / 106; unpickled and projected in Python they were
# 172 / 240 and 153 / 195). A cycle with less time left than that leaves it to the next one, but
# at most MAX_DEFERRED cycles in a row (on a machine whose every cycle is that slow, answers
# still come in; each deferral also delays the next request).
READ_US = 120.0
SWITCH_US = 150.0
MAX_DEFERRED = 2


def _percentiles(ms: list[float]) -> dict[str, float]:
    a = np.array(ms) if ms else np.zeros(1)
    return {
        "replan_ms_p50": float(np.percentile(a, 50)),
        "replan_ms_p99": float(np.percentile(a, 99)),
        "replan_ms_max": float(a.max()),
    }


def _summary(stats: ReplanStats, late: int, mode: str) -> dict[str, Any]:
    """summary.json's `planner` (the first plan is counted among the re-plans)."""
    return {
        "mode": mode,
        "replans": stats.replans,
        **_percentiles(stats.ms),
        "late_plans": late,
        "hard": stats.hard,
        "soft_only": stats.soft,
        "failed": stats.failed,
        "kept": stats.kept,
        "rejected": stats.rejected,
    }


def rate_while_moving(answer_steps: list[int], obstacle_position: np.ndarray, dt: float) -> float:
    """Re-plans answered per second over the control steps at which some obstacle moved (0 when
    none moved): the planner's effective rate where it matters."""
    if len(obstacle_position) < 2 or obstacle_position.shape[1] == 0:
        return 0.0
    step = np.linalg.norm(np.diff(obstacle_position, axis=0), axis=2).max(axis=1)
    moving = np.r_[False, step > 1e-9]
    if not moving.any():
        return 0.0
    answered = np.zeros(len(moving), dtype=bool)
    answered[np.asarray(answer_steps, dtype=int)] = True
    return float(np.count_nonzero(answered & moving) / (np.count_nonzero(moving) * dt))


class CurveLog:
    """The latent curves of the paths switched in, for the run's figure: at most one per
    `every` control steps (and the last one), so a long run at 100 re-plans a second keeps
    about 10 a second, not all of them; past `limit` curves, every second one is dropped and
    `every` doubles, so an hour-long run keeps at most `limit` (3.2 kB each for 200 samples)
    evenly spread, not the 10 a second (about 2 MiB a minute) it would otherwise keep."""

    def __init__(self, replanner: Replanner, every: int = 100, limit: int = 1200) -> None:
        self.every = every
        self.limit = limit
        self._kept: list[tuple[int, np.ndarray]] = []
        self._latest: tuple[int, np.ndarray] | None = None
        if replanner.geodesic is not None:
            self.add(0, replanner.geodesic.latent)

    def add(self, step: int, latent: np.ndarray) -> None:
        if not self._kept or step - self._kept[-1][0] >= self.every:
            self._kept.append((step, latent))
            self._latest = None
            if len(self._kept) > self.limit:
                self._kept = self._kept[::2]  # the first stays; still one per (doubled) interval
                self.every *= 2
        else:
            self._latest = (step, latent)

    def items(self) -> list[tuple[int, np.ndarray]]:
        """(step, latent curve) in order, the last path switched in among them."""
        return self._kept + ([self._latest] if self._latest is not None else [])


class PlannerLoss:
    """What the loop does when the planner is gone: it keeps the last path and brakes to rest
    along it (PathTiming.stop), once, at the first step it sees the loss."""

    def __init__(self) -> None:
        self.braked_step: int | None = None

    def brake(self, i: int, ctrl: CartesianController) -> None:
        if self.braked_step is None:
            ctrl.timing.stop()
            self.braked_step = i

    def figures(self, died: bool) -> dict[str, Any]:
        return {"planner_died": died, "braked_at_step": self.braked_step}


class LockstepReplans:
    """Re-plan in the control loop's own thread every `steps` steps of simulated time. Fault
    injection: `kill()` (no more re-plans), `delay` (s: each answer is held back that long and
    dropped if the command has passed its join pose by then)."""

    def __init__(self, replanner: Replanner, steps: int) -> None:
        self.replanner, self.steps = replanner, steps
        self.answer_steps: list[int] = []
        self.curves = CurveLog(replanner)  # the latent curves of the paths switched in
        self.delay = 0.0
        self.died = False
        self.late = 0
        self.loss = PlannerLoss()
        self._held: tuple | None = None  # a delayed answer: (due step, path, start s, join s, prev)
        self.legs = 0  # legs of a repeated skill begun after the first
        self._leg_retry = 0

    def kill(self) -> None:
        self.died = True

    def step(self, i: int, ctrl: CartesianController, obs: Spheres) -> None:
        cmd = ctrl.timing.last_command
        if cmd is None:
            return
        if self.died:
            self.loss.brake(i, ctrl)
            return
        if self._held is not None:
            self._deliver(i, ctrl, cmd.s)
            return
        if i % self.steps or not self.replanner.obstacles_moved(obs):
            return
        prev = self.replanner.path
        join = self.replanner.join_at(cmd.s, cmd.s_dot)
        new = self.replanner.replan(cmd.s, cmd.s_dot, obs)
        if self.delay > 0.0:
            self._held = (i + max(1, round(self.delay / ctrl.timing.dt)), new, cmd.s, join, prev)
            return
        self.answer_steps.append(i)
        if new is not None:
            ctrl.set_path(new, near=0.0)  # the new path starts at the command
            self._curve(i)

    def leg(self, i: int, ctrl: CartesianController, goal: np.ndarray, obs: Spheres) -> None:
        """At rest at the end of a path: plan the next leg, from the command's pose to `goal`
        (a repeated skill), and follow it; if there is none now, try again 0.1 s later."""
        cmd = ctrl.timing.last_command
        if cmd is None or self.died or i < self._leg_retry:
            return
        self.replanner.goal = np.asarray(goal, dtype=float)
        try:
            path = self.replanner.first_path(cmd.pose, obs)
        except PlanningError:
            self._leg_retry = i + 100
            return
        ctrl.set_path(path, near=0.0)
        self.legs += 1
        self._curve(i)

    def _deliver(self, i: int, ctrl: CartesianController, s_now: float) -> None:
        due, new, start_s, join, prev = self._held
        if i < due:
            return
        self._held = None
        self.answer_steps.append(i)
        if new is None:
            return
        if s_now >= join:  # too late: keep tracking the path the controller has
            self.late += 1
            self.replanner.path = prev
            return
        ctrl.set_path(new, near=s_now - start_s)
        self._curve(i)

    def _curve(self, i: int) -> None:
        assert self.replanner.geodesic is not None
        self.curves.add(i, self.replanner.geodesic.latent)

    def finish(self) -> dict[str, Any]:
        out = _summary(self.replanner.stats, self.late, "lockstep")
        out.update(self.loss.figures(self.died), legs=self.legs)
        return out


class AsyncReplans:
    """Re-plans from the planner process: poll every step; while the obstacles move (by more
    than the replanner's `moved`), ask again as soon as a usable answer is read, or, after one
    that was not, once `steps` steps have passed since the last request."""

    def __init__(self, replanner: Replanner, steps: int, cpu: int | None = None) -> None:
        self.steps = steps
        # this side's copy of the replanner only remembers where the obstacles were when asked
        self.replanner = replanner
        self.first = replanner.stats.ms[:]  # the first plan, made before the process started
        self.curves = CurveLog(replanner)
        self.proc = PlannerProcess(replanner, cpu)
        self._last_request = -steps
        self.wall_ms: list[float] = []  # request to answer, as the control side saw it
        self.answer_steps: list[int] = []  # the control step at which each answer arrived
        self._arrived: AnswerNote | None = None  # a usable answer's numbers, to be read
        self._pending: PlanAnswer | None = None  # read, to be switched in next step
        self.delay = 0.0  # fault injection: the planner answers this much later (s)
        self.loss = PlannerLoss()
        self.legs = 0  # legs of a repeated skill begun after the first
        self._leg_retry = 0
        self.deferred = 0  # reads and switches left to a later step (too little time left)
        self._deferred_run = 0  # of them, in the cycles just before this one

    def kill(self) -> None:
        """Fault injection: the planner process is killed (SIGKILL)."""
        self.proc.kill()

    def step(
        self, i: int, ctrl: CartesianController, obs: Spheres, budget_us: float = math.inf
    ) -> None:
        """One control step's share: switch in the answer read last step; or read the answer
        that arrived (copy it out, rebuild its path); or look whether one has arrived and, if it
        is usable, ask at once for the next plan, based on it and from the command's place on
        it (from the answer's numbers alone: the planner works while the loop reads and
        switches); or ask again. Reading and switching (projecting the command onto the new
        path) cost about 0.06 and 0.1 ms inside the loop; they happen in two steps, never one,
        and only in a step with `budget_us` left for them (READ_US, SWITCH_US; else a later
        step does it): the join pose lies at least 1 cm ahead, the command moves under 0.3 mm a
        step."""
        cmd = ctrl.timing.last_command
        if cmd is None:
            return
        proc = self.proc
        if proc.died or (i % 50 == 0 and not proc.check_alive()):
            self.loss.brake(i, ctrl)
            return
        if self._pending is not None:
            if self._defer(budget_us, SWITCH_US):
                return
            ans, self._pending = self._pending, None
            if cmd.s >= ans.join_s:  # (the request based on it will be answered in vain)
                proc.late += 1
                return
            ctrl.set_path(ans.path, near=cmd.s - ans.start_s)  # the new path starts at start_s
            proc.accept(ans)
            if ans.goal is not None:  # a new leg
                self.replanner.goal = ans.goal
                self.legs += 1
            if ans.latent is not None:
                self.curves.add(i, ans.latent)
            return
        if self._arrived is not None:
            if self._defer(budget_us, READ_US):
                return
            note, self._arrived = self._arrived, None
            self._pending = proc.fetch(note)
            return
        was = proc.in_flight
        note = proc.peek(cmd.s)
        if was and not proc.in_flight:
            self.wall_ms.append((time.perf_counter() - proc.sent_at) * 1e3)
            self.answer_steps.append(i)
        if note is not None:
            self._arrived = note
            if self.replanner.obstacles_moved(obs):  # the planner need not wait for the read
                self._ask(i, cmd.s - note.start_s, cmd.s_dot, obs, note.path_id)
            return
        if (proc.in_flight or i - self._last_request < self.steps
                or not self.replanner.obstacles_moved(obs)):  # fmt: skip
            return
        self._ask(i, cmd.s, cmd.s_dot, obs)

    def _defer(self, budget_us: float, cost_us: float) -> bool:
        """Whether to leave a read or switch costing about `cost_us` to a later cycle."""
        if budget_us >= cost_us or self._deferred_run >= MAX_DEFERRED:
            self._deferred_run = 0
            return False
        self.deferred += 1
        self._deferred_run += 1
        return True

    def leg(self, i: int, ctrl: CartesianController, goal: np.ndarray, obs: Spheres) -> None:
        """At rest at the end of a path: ask the planner process for the next leg, from the
        command's pose to `goal`; it is switched in like a re-plan (and asked again 0.1 s later
        if the planner found none)."""
        cmd, proc = ctrl.timing.last_command, self.proc
        busy = self._pending is not None or self._arrived is not None
        if cmd is None or proc.died or proc.in_flight or busy:
            return
        if i < self._leg_retry:
            return
        proc.request_leg(cmd.s, goal, cmd.pose, obs)
        self.replanner.remember(obs)
        self._last_request = i
        self._leg_retry = i + 100

    def _ask(
        self, i: int, s: float, s_dot: float, obs: Spheres, based_on: int | None = None
    ) -> None:
        self.proc.request(s, s_dot, obs, based_on, self.delay)
        self.replanner.remember(obs)
        self._last_request = i

    def finish(self) -> dict[str, Any]:
        stats = self.proc.close()
        if not isinstance(stats, ReplanStats):  # the process died: what the control side saw
            stats = ReplanStats(replans=len(self.wall_ms), ms=self.wall_ms)
        else:
            stats.ms = self.first + stats.ms
        out = _summary(stats, self.proc.late, "realtime")
        out.update({f"answer_{k}": v for k, v in _percentiles(self.wall_ms).items()})
        out["answers"] = len(self.wall_ms)
        out["deferred"] = self.deferred
        out.update(self.loss.figures(self.proc.died), legs=self.legs)
        return out
