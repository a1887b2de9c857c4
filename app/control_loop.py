"""The control loop: one object that runs any robot on any clock.

One cycle reads as one line: `clock.wait -> obstacles.read -> observers.see -> robot.read ->
controller.step -> robot.write -> observers.stepped -> re-plans -> record`. What differs between
a lock-step simulation, a paced one and a Franka is plugged in: the clock (app.clocks), the
robot (read q, dq; write torque), the obstacle source (app.obstacle_sources) and the observers
(the simulated world, sim.mujoco_world, steps its physics and counts contacts as one). Re-plans
asked for in lock-step are answered before the step that uses them (deterministic); those of the
planner process are polled after the torque is written, within the time left in the period.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from tqdm import tqdm

from app.clocks import Clock
from app.motion import MotionEvents
from app.obstacle_sources import ObstacleSource
from app.resident_memory import resident_mb
from app.run_log import RunLog
from controller.controller import CartesianController, StepInfo
from controller.interface import RobotInterface
from geometry.spheres import Spheres
from replanning.replan_loop import AsyncReplans, LockstepReplans
from robots.franka import RobotError
from sim.faults import FaultInjector

TAIL_US = 80.0  # a real-time cycle's work after its re-plan share: contacts and logging


class Observer(Protocol):
    """Watches the run, or (a simulated world) moves with it."""

    def see(self, i: int, t: float, obstacles: Spheres) -> None:
        """Before cycle i's step: where the obstacles are at its time t."""
        ...

    def stepped(self, i: int, q: np.ndarray, dq: np.ndarray, info: StepInfo) -> None:
        """After cycle i's torque is written: the joint state the step read, what it did."""
        ...


@dataclass
class LoopEnd:
    cycles: int  # the cycles run
    stop_reason: str  # why it stopped before the end ("" if it did not)
    seen: Spheres  # the obstacles the controller was last given


class ControlLoop:
    """Cycles of `clock` on `robot` with `ctrl`, the obstacles from `obstacles`, re-planned by
    `replans` (None: the first path only), recorded in `log` (None: not recorded), around the
    `observers`; `events` changes the path at set times, `faults` injects a scenario's faults."""

    def __init__(
        self,
        clock: Clock,
        robot: RobotInterface,
        ctrl: CartesianController,
        obstacles: ObstacleSource,
        dt: float,
        replans: LockstepReplans | AsyncReplans | None = None,
        observers: tuple[Observer, ...] = (),
        log: RunLog | None = None,
        events: MotionEvents | None = None,
        faults: FaultInjector | None = None,
    ) -> None:
        self.clock, self.robot, self.ctrl, self.obstacles = clock, robot, ctrl, obstacles
        self.dt, self.replans, self.observers, self.log = dt, replans, observers, log
        self.events, self.faults = events, faults if faults else None
        self._before_step = isinstance(replans, LockstepReplans)
        self._planner_pid = replans.proc.pid if isinstance(replans, AsyncReplans) else None
        self.seen: Spheres | None = None

    def cycle(self, i: int) -> StepInfo | None:
        """Run cycle i; its step's result (None: the clock says the run is over)."""
        t = self.clock.wait(i)
        if t is None:
            return None
        c0 = time.perf_counter()
        ctrl, replans, faults = self.ctrl, self.replans, self.faults
        if self.events is not None:
            self.events.before(t, ctrl)
        obs, seen = self.obstacles.read(i, t)
        self.seen = seen
        for o in self.observers:
            o.see(i, t, obs)
        if faults is not None:
            if replans is not None:
                if i == faults.kill_step:
                    replans.kill()
                replans.delay = faults.planner_delay(i)
            ctrl.force_infeasible = faults.qp_infeasible(i)
        replan_us = 0.0
        if self._before_step and i > 0:
            r0 = time.perf_counter()
            replans.step(i, ctrl, seen)
            replan_us = (time.perf_counter() - r0) * 1e6
        q, dq = self.robot.read_joint_state()
        t0 = time.perf_counter()
        info = ctrl.step(*(faults.joint_state(q, dq) if faults is not None else (q, dq)), seen)
        step_us = (time.perf_counter() - t0) * 1e6
        if self.events is not None:
            self.events.after(i, info, ctrl, replans, seen)
        self.robot.write_torque(info.tau)
        for o in self.observers:
            o.stepped(i, q, dq, info)
        if replans is not None and not self._before_step and i > 0:
            # at the end of the cycle, reading or switching in an answer only if the time left
            # in this period allows (replanning.replan_loop.READ_US, SWITCH_US)
            r0 = time.perf_counter()
            replans.step(i, ctrl, seen, budget_us=self.dt * 1e6 - (r0 - c0) * 1e6 - TAIL_US)
            replan_us = (time.perf_counter() - r0) * 1e6
        if (rec := self.log) is not None:
            rec.record(i, t, q, dq, info, obs.position, step_us)
            rec["replan_us"][i] = replan_us
            if i % 1000 == 0:  # two small file reads a second
                child = resident_mb(self._planner_pid) if self._planner_pid else np.nan
                rec["rss_mb"][i // 1000] = (resident_mb(), child)
            rec["cycle_us"][i] = (time.perf_counter() - c0) * 1e6
        return info

    def run(self, n: int, progress: str | None = None, stop_on_fault: bool = False) -> LoopEnd:
        """Up to n cycles, the garbage collector paused meanwhile (a 1 kHz loop must not wait
        for it). progress: the label of a progress bar (None: none). stop_on_fault (a robot):
        Ctrl-C, a robot error or any fault of the loop ends the run, with the reason, instead of
        raising; the clock is stopped (a robot brakes and holds) however the loop ends."""
        count, reason = 0, ""
        gc_was_enabled = gc.isenabled()
        bar = tqdm(total=n, unit="step", desc=progress, disable=progress is None,
                   mininterval=0.5, leave=False)  # fmt: skip
        try:
            self.clock.start()
            gc.disable()
            for i in range(n):
                if self.cycle(i) is None:
                    break
                count = i + 1
                if i % 100 == 0:
                    bar.update(min(100, n - i))
        except KeyboardInterrupt:
            if not stop_on_fault:
                raise
            reason = "interrupted (Ctrl-C)"
        except RobotError as exc:
            if not stop_on_fault:
                raise
            reason = str(exc)
        except Exception as exc:  # a fault of the loop: the robot must still be stopped
            if not stop_on_fault:
                raise
            reason = f"{type(exc).__name__}: {exc}"
        finally:
            why = self.clock.stop()
            if gc_was_enabled:
                gc.enable()
            bar.close()
        seen = self.obstacles.first() if self.seen is None else self.seen
        return LoopEnd(count, reason or why, seen)
