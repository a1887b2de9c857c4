"""The Franka through franky (libfranka's network protocol): a real FR3, or franky-sim's simulated
one, as the control loop sees a robot: it reads the joint state and the robot's clock and writes
a torque.

libfranka runs its own 1 kHz loop in a thread of franky's; the torque written here is picked up in
its next cycle (`SimpleTorqueMotion`). The robot adds gravity to what it is sent, so the torque
sent is the controller's minus the model's gravity g(q) (the controller's torque holds g). The
robot ramps each torque step to at most `max_delta_tau` (the robot file's torque-rate limit times
the control period), and stops the motion when no torque arrives for `signal_timeout`. A state
whose time has not moved for STALE_S means the connection is gone, and a motion the robot ended
itself (a reflex, the watchdog) shows in `check_motion`: both raise RobotError, whose one-line
message the caller reports.

On a kernel without real-time capabilities (a desktop, a CI machine, franky-sim) libfranka must
be told to ignore them (`realtime=False`); a real robot runs with them enforced.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
import pinocchio as pin

from controller.robot_model import RobotModel

STALE_S = 0.25  # s: no new state for this long (libfranka sends one every 1 ms): connection lost
CYCLE = 0.001  # s: libfranka's control cycle (max_delta_tau is per cycle)
PREEMPTED = "preempted"  # libfranka's word for a motion ended by a stop command


class RobotError(RuntimeError):
    """The robot cannot be reached, or stopped the motion (a one-line message)."""


class FrankaRobot:
    """A Franka arm reached over the network at `host`."""

    def __init__(
        self,
        host: str,
        model: RobotModel,
        torque_step: float,
        realtime: bool = True,
        signal_timeout: float = 0.05,
    ) -> None:
        """model: the arm's Pinocchio model (its gravity is taken off the torque sent);
        torque_step: Nm, the largest change of the sent torque per 1 ms cycle (CYCLE)."""
        import franky  # imported here: only a run on the Franka needs libfranka

        self._franky = franky
        config = franky.RealtimeConfig.Enforce if realtime else franky.RealtimeConfig.Ignore
        policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
        try:
            self.robot = franky.Robot(host, realtime_config=config)
        except Exception as exc:  # libfranka's NetworkException, IncompatibleVersionException...
            raise RobotError(f"--host {host}: cannot connect to the robot: {exc}") from None
        finally:
            if not realtime:
                # libfranka raises the calling thread to SCHED_FIFO where it may (as root), even
                # told to ignore real time; a Python thread that polls at FIFO priority is then
                # throttled by the kernel (50 ms every second) and so is all it forks later
                os.sched_setscheduler(0, policy, param)
        self.host = host
        self.model, self._data = model, model.new_data()
        self.torque_step, self.signal_timeout = float(torque_step), float(signal_timeout)
        self._motion: Any = None
        self._q = np.zeros(model.model.nq)
        self._time = -1.0  # s: the robot's clock at the last state read
        self._seen_at = time.perf_counter()  # when that state was new

    # ---- reading ------------------------------------------------------------------------------
    def read_joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (7,) rad and velocities (7,) rad/s of the latest state; RobotError if
        the states stopped coming."""
        try:
            s = self.robot.state
        except Exception as exc:
            raise RobotError(f"robot at {self.host}: reading its state failed: {exc}") from None
        t = float(s.time.to_sec())
        now = time.perf_counter()
        if t != self._time:
            self._time, self._seen_at = t, now
        elif now - self._seen_at > STALE_S:
            raise self._lost(now - self._seen_at)
        self._q = np.array(s.q, dtype=float)
        return self._q.copy(), np.array(s.dq, dtype=float)

    def _lost(self, quiet: float) -> RobotError:
        return RobotError(f"robot at {self.host}: no new state for {1e3 * quiet:.0f} ms: the "
                          "connection is lost")

    @property
    def time(self) -> float:
        """s: the robot's clock at the last state read."""
        return self._time

    def wait_for_cycle(self, timeout: float = STALE_S) -> None:
        """Return once the robot's clock has moved past the last state read (its next 1 ms
        cycle); RobotError if it does not within `timeout`."""
        t0 = time.perf_counter()
        while True:
            try:
                now = float(self.robot.state.time.to_sec())
            except Exception as exc:
                raise RobotError(f"robot at {self.host}: reading its state failed: "
                                 f"{exc}") from None  # fmt: skip
            if now != self._time:
                return
            if time.perf_counter() - t0 > timeout:
                raise self._lost(time.perf_counter() - self._seen_at)
            time.sleep(0.0001)

    # ---- moving -------------------------------------------------------------------------------
    def move_to(self, q: np.ndarray, speed: float = 0.1) -> None:
        """Bring the arm to the joint positions q (7,) with libfranka's jerk-limited joint motion
        at `speed` of its top dynamics (blocks until there)."""
        try:
            self.robot.relative_dynamics_factor = float(speed)
            self.robot.move(self._franky.JointMotion([float(v) for v in q]))
        except Exception as exc:
            raise RobotError(f"robot at {self.host}: the move to the start failed: {exc}") from None

    def start_torque(self) -> None:
        """Start streaming torques: until the first write the robot holds itself against gravity
        alone."""
        self._motion = self._franky.SimpleTorqueMotion(
            signal_timeout=self.signal_timeout, max_delta_tau=self.torque_step
        )
        try:
            self.robot.move(self._motion, asynchronous=True)
        except Exception as exc:
            raise RobotError(f"robot at {self.host}: the torque motion did not start: "
                             f"{exc}") from None

    def check_motion(self) -> None:
        """RobotError if the torque motion is no longer running (the robot ended it: a reflex,
        its watchdog, a lost connection), with the robot's reason."""
        if self._motion is None or self.robot.is_in_control:
            return
        try:
            self.robot.poll_motion()  # raises the error the motion ended with
        except Exception as exc:
            raise RobotError(f"robot at {self.host}: the robot ended the motion: {exc}") from None
        raise RobotError(f"robot at {self.host}: the robot ended the motion")

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) (7,) Nm of the model: what the robot adds to the torque it is sent."""
        return pin.computeGeneralizedGravity(self.model.model, self._data, q).copy()

    def write_torque(self, tau: np.ndarray) -> None:
        """Send the controller's torque tau (7,) Nm (gravity included), held until the next
        write: the robot is sent tau - g(q) at the last state read."""
        if self._motion is None:
            raise RobotError("write_torque before start_torque")
        self._motion.set_torque(np.asarray(tau, dtype=float) - self.gravity(self._q))

    def stop(self) -> str | None:
        """End the motion (the robot brakes and holds); None, or why it had already ended (the
        motion's own error, e.g. a lost connection)."""
        self._motion = None
        try:
            self.robot.stop()
            self.robot.join_motion()
        except Exception as exc:
            if PREEMPTED in str(exc):  # what the stop itself makes the running motion say
                return None
            return f"robot at {self.host}: {exc}"
        return None
