"""Online Ruckig timing (1 DoF, on the scaled arc length s) of a `PosePath` at the control rate.

Each step advances s towards the next stop point (target velocity and acceleration 0) with
max_velocity = the path's look-ahead speed cap (curvature and speed limits) and max_acceleration =
the tangential share of the acceleration budget, so the Cartesian limits of `TimingLimits` hold.
A replacement path continues from the projection of the current command (docs/design.md section 5).
Ruckig's `intermediate_positions` is never used (the community build sends it to a cloud API).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, RuckigError

from controller.pose_path import PosePath
from controller.robot_config import TimingLimits
from geometry.pose import Pose, pose

Array = NDArray[np.float64]

_AHEAD = 1e-9  # a stop closer than this ahead of s counts as reached
MIN_CAP = 1e-4  # the speed cap never below this (Ruckig needs a positive one)


class CartesianCommand(NamedTuple):
    """Commanded TCP state in the world frame (quat (w, x, y, z), sign continuous over time)."""

    position: Array
    quat: Array
    lin_vel: Array
    ang_vel: Array
    lin_acc: Array
    ang_acc: Array
    s: float
    s_dot: float
    done: bool
    s_ddot: float = 0.0

    @property
    def pose(self) -> Pose:
        """The commanded pose."""
        return pose(self.position, self.quat)


class PathTiming:
    """Ruckig time parametrisation of a pose path, stepped once per control period."""

    def __init__(self, limits: TimingLimits, dt: float = 0.001) -> None:
        if not dt > 0.0:
            raise ValueError("dt must be positive")
        self._limits = limits
        self._dt = dt
        self._ruckig = Ruckig(1, dt)
        self._inp = InputParameter(1)
        self._out = OutputParameter(1)
        self._inp.max_jerk = [limits.max_jerk]
        self._inp.target_velocity = [0.0]
        self._inp.target_acceleration = [0.0]
        self._path: PosePath | None = None
        self._last: CartesianCommand | None = None
        self._stops: tuple[float, ...] = ()
        self._target = 0  # index of the next stop = index of the piece being timed
        self._s = self._sd = self._sdd = 0.0
        self._cap = -1.0
        self._sign = 1.0
        self._done = False
        self._stopping = False  # braking to rest along the path (stop())
        self._lag_scale = 1.0  # share of the path's speed cap the TCP's lag allows (follow_lag)
        self.errors = 0  # Ruckig results < 0 (or exceptions); each held the last command

    # ------------------------------------------------------------------ state
    @property
    def ruckig_input(self) -> InputParameter:
        """Ruckig's input parameter, as the last step left it (read by bench/step_floor)."""
        return self._inp

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def path(self) -> PosePath | None:
        return self._path

    @property
    def done(self) -> bool:
        return self._done

    @property
    def stopping(self) -> bool:
        """Whether the timing is braking to rest (or at rest) after stop()."""
        return self._stopping

    @property
    def last_command(self) -> CartesianCommand | None:
        return self._last

    def reset(self) -> None:
        """Forget the path and the command: the next `set_path` starts at s = 0 at rest."""
        self._path = None
        self._last = None
        self._done = False

    # ------------------------------------------------------------------ path
    def set_path(self, path: PosePath, near: float | None = None) -> None:
        """Time `path` from now on; a replacement continues from the current command, projected
        onto the new path (`near`: a guess of the command's s on it, PosePath.project)."""
        if path.limits != self._limits:
            raise ValueError("the path was built with other TimingLimits than this timing")
        cmd = self._last
        if cmd is None:
            s, sd, sdd, sign = 0.0, 0.0, 0.0, 1.0
        else:
            s = path.project(cmd.position, cmd.quat, near)
            piece = path.piece_of(s)
            _, q, tp, tw, kp, kw = path.evaluate(s, 1.0, 0.0, piece)  # X'(s) and X''(s)
            r2 = path.rho**2
            g = float(tp @ tp + r2 * (tw @ tw))
            # least-squares speed along the new tangent: equals the old s_dot if tangents agree
            sd = max(0.0, float(tp @ cmd.lin_vel + r2 * (tw @ cmd.ang_vel)) / g)
            ra = cmd.lin_acc - kp * sd * sd
            rw = cmd.ang_acc - kw * sd * sd
            sdd = float(tp @ ra + r2 * (tw @ rw)) / g
            if sd == 0.0:
                sdd = max(sdd, 0.0)
            # within the new path's limits: the curvature difference between the two paths
            # must not pass into the timing (re-planned every 10 ms it compounded to 500x)
            a_max = path.tangential_acceleration
            sd = min(sd, path.speed_cap(s, path.piece_of(s)))
            sdd = min(max(sdd, -a_max), a_max)
            sign = 1.0 if float(q @ cmd.quat) >= 0.0 else -1.0
        stops = path.stops
        target = next((i for i, st in enumerate(stops) if st > s + _AHEAD), len(stops) - 1)
        self._path, self._stops, self._target, self._sign = path, stops, target, sign
        self._s, self._sd, self._sdd = s, sd, sdd
        self._done = self._stopping = False
        inp = self._inp
        inp.control_interface = ControlInterface.Position
        inp.current_position = [s]
        inp.current_velocity = [sd]
        inp.current_acceleration = [sdd]
        inp.target_position = [stops[target]]
        inp.max_acceleration = [path.tangential_acceleration]
        self._cap = path.speed_cap(s, target)
        inp.max_velocity = [self._cap]

    def follow_lag(self, lag: float) -> None:
        """How far (m) the TCP is behind the command: from the next step the command's speed
        cap is scaled by 1 up to `lag_slow`, falling linearly to 0 at `lag_stop` (Ruckig brakes
        within the path's limits when the cap drops below the current speed)."""
        lim = self._limits
        span = max(lim.lag_stop - lim.lag_slow, 1e-9)
        self._lag_scale = min(1.0, max(0.0, (lim.lag_stop - lag) / span))

    def stop(self) -> None:
        """Brake to rest along the current path (Ruckig's velocity interface: target speed 0
        within the path's tangential acceleration and the jerk limit), then hold the pose: what
        the loop does when it can no longer trust the path (the planner died). A later
        set_path moves on again."""
        if self._path is None or self._stopping:
            return
        self._stopping = True
        inp = self._inp
        inp.control_interface = ControlInterface.Velocity
        inp.current_position, inp.current_velocity = [self._s], [self._sd]
        inp.current_acceleration = [self._sdd]
        inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
        inp.max_velocity = [max(self._cap, self._sd)]

    # ------------------------------------------------------------------ step
    def step(self) -> CartesianCommand:
        """Advance one period and return the command (held, once done)."""
        path = self._path
        if path is None:
            raise RuntimeError("set_path() before step()")
        if self._done and self._last is not None:
            return self._last
        if self._stopping:
            return self._brake_step(path)
        inp, out = self._inp, self._out
        piece = self._target
        cap = max(path.speed_cap(self._s, piece) * self._lag_scale, MIN_CAP)
        if cap != self._cap:
            self._cap = cap
            inp.max_velocity = [cap]
        try:
            res = self._ruckig.update(inp, out)
        except RuckigError:
            res = Result.Error
        if res == Result.Working:
            out.pass_to_input(inp)
            s, sd, sdd = out.new_position[0], out.new_velocity[0], out.new_acceleration[0]
        elif res == Result.Finished:
            s, sd, sdd = self._stops[piece], 0.0, 0.0
            if piece == len(self._stops) - 1:
                self._done = True
            else:
                self._target = piece + 1
                inp.current_position = [s]
                inp.current_velocity = [0.0]
                inp.current_acceleration = [0.0]
                inp.target_position = [self._stops[piece + 1]]
        else:  # hold the last commanded pose, at rest, and retry next period
            self.errors += 1
            s, sd, sdd = self._s, 0.0, 0.0
        return self._emit(path, s, sd, sdd, piece)

    def _emit(
        self, path: PosePath, s: float, sd: float, sdd: float, piece: int
    ) -> CartesianCommand:
        """Keep (s, s_dot, s_ddot) and return (and remember) the command the path gives there."""
        self._s, self._sd, self._sdd = s, sd, sdd
        p, q, v, w, a, al = path.evaluate(s, sd, sdd, piece)
        if self._sign < 0.0:
            q = -q
        cmd = CartesianCommand(p, q, v, w, a, al, s, sd, self._done, sdd)
        self._last = cmd
        return cmd

    def _brake_step(self, path: PosePath) -> CartesianCommand:
        """One period of stop(): s_dot down to 0, s kept on the path."""
        inp, out = self._inp, self._out
        try:
            res = self._ruckig.update(inp, out)
        except RuckigError:
            res = Result.Error
        if res == Result.Working:
            out.pass_to_input(inp)
            s, sd, sdd = out.new_position[0], max(out.new_velocity[0], 0.0), out.new_acceleration[0]
        else:  # at rest (Finished) or a Ruckig error: hold where it is
            s, sd, sdd = self._s, 0.0, 0.0
            self._done = True
            self.errors += res != Result.Finished
        s = min(s, path.length)
        return self._emit(path, s, sd, sdd, path.piece_of(s))
