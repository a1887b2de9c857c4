"""The time series of a run (log.npz), recorded one control step at a time, the same for a run in
MuJoCo and on a robot (what a robot does not report, its contacts, stays False)."""

from __future__ import annotations

import numpy as np

from controller.controller import PARTS, StepInfo
from controller.quaternion import matrix_to_quat


class RunLog:
    """Arrays for n control steps and k obstacles, every page written when made (no first-touch
    page faults inside a 1 kHz loop)."""

    def __init__(self, n: int, k_obs: int) -> None:
        self.arrays: dict[str, np.ndarray] = {
            "time": np.zeros(n),
            "q": np.zeros((n, 7)),
            "dq": np.zeros((n, 7)),
            "tau": np.zeros((n, 7)),
            "command_pose": np.zeros((n, 7)),
            "tcp_pose": np.zeros((n, 7)),
            "clearance": np.full(n, np.inf),
            # the capsules' smallest distance to the table top
            "table_clearance": np.full(n, np.inf),
            "qp_pairs": np.zeros(n, dtype=np.int16),
            "fallback": np.zeros(n, dtype=bool),
            "relaxed": np.zeros(n, dtype=bool),  # of the fallbacks: the relaxed QP's torque sent
            "qp_obstacle_active": np.zeros(n, dtype=bool),  # an obstacle-distance row bound
            "obstacle_contact": np.zeros(n, dtype=bool),  # an obstacle touches the arm (MuJoCo)
            "table_contact": np.zeros(n, dtype=bool),  # the arm touches the table (MuJoCo)
            "step_us": np.zeros(n),
            "obstacle_position": np.zeros((n, k_obs, 3)),
            "cycle_us": np.zeros(n),  # the whole iteration: re-plan poll, control step, robot
            "replan_us": np.zeros(n),  # of it: asking for, polling and switching in re-plans
            # each second: this process's resident memory, the planner's
            "rss_mb": np.full((n // 1000 + 1, 2), np.nan),
        }
        self.parts = {p: np.zeros(n) for p in PARTS}
        self.tcp_rotation = np.zeros((n, 3, 3))
        for a in (*self.arrays.values(), self.tcp_rotation, *self.parts.values()):
            if a.size:
                a.fill(a.flat[0])

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    def record(self, i: int, t: float, q: np.ndarray, dq: np.ndarray, info: StepInfo,
               obstacle_position: np.ndarray, step_us: float) -> None:  # fmt: skip
        """Step i at time t: the joint state the controller stepped on, what it did, and where
        it saw the obstacles."""
        log = self.arrays
        log["time"][i] = t
        log["q"][i], log["dq"][i], log["tau"][i] = q, dq, info.tau
        log["command_pose"][i, :3], log["command_pose"][i, 3:] = (
            info.command_position,
            info.command_quat,
        )
        log["tcp_pose"][i, :3] = info.tcp_position
        self.tcp_rotation[i] = info.tcp_rotation  # to quaternions at the end, all at once
        log["clearance"][i] = info.min_clearance
        log["table_clearance"][i] = info.table_clearance
        log["qp_pairs"][i] = info.n_pairs
        log["fallback"][i] = info.fallback
        log["relaxed"][i] = info.relaxed
        log["qp_obstacle_active"][i] = info.obstacle_active
        log["step_us"][i] = step_us
        log["obstacle_position"][i] = obstacle_position
        for p, v in info.part_us.items():
            self.parts[p][i] = v

    def finish(self, radius: np.ndarray, count: int | None = None) -> dict[str, np.ndarray]:
        """The log of the first `count` steps (None: all), with each part's step times, the
        obstacles' radii and the TCP orientations as quaternions (one scipy call, where one a
        step took 176 us inside the loop)."""
        n = len(self.arrays["time"]) if count is None else count
        log = {k: v if k == "rss_mb" or count is None else v[:n] for k, v in self.arrays.items()}
        for p in PARTS:
            log[f"part_us_{p}"] = self.parts[p] if count is None else self.parts[p][:n]
        log["obstacle_radius"] = np.asarray(radius, dtype=float).copy()
        if n:
            log["tcp_pose"][:, 3:] = matrix_to_quat(self.tcp_rotation[:n])
        return log
