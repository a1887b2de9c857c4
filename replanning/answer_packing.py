"""A planner answer as one flat float64 array, for the shared answer block between the planner
process and the control loop: unpacking it costs a copy and a few views, where unpickling the
same answer cost 170-240 us inside the loop (62 us alone), most of a cycle's spare time.

Layout: eight numbers (path id, based-on id, start and join arc length, plan wall time, the
packed path's length, the latent curve's rows, the goal's length), then the path
(PosePath.to_array), the latent curve (N, 2) and the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.pose_path import PosePath
from controller.robot_config import TimingLimits

HEADER = 8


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


def pack_answer(ans: PlanAnswer) -> np.ndarray:
    """`ans` as one float64 array (`unpack_answer` reads it)."""
    path = ans.path.to_array() if ans.path is not None else np.empty(0)
    latent = np.empty((0, 2)) if ans.latent is None else np.asarray(ans.latent, dtype=float)
    goal = np.empty(0) if ans.goal is None else np.asarray(ans.goal, dtype=float).ravel()
    head = (ans.path_id, ans.based_on, ans.start_s, ans.join_s, ans.ms, len(path), len(latent),
            len(goal))  # fmt: skip
    return np.concatenate((np.asarray(head, dtype=float), path, latent.ravel(), goal))


def unpack_answer(flat: np.ndarray, limits: TimingLimits) -> PlanAnswer:
    """The answer `pack_answer` packed into `flat`, its path for `limits` (those the planner
    built it with). The path's arrays are views of `flat`; the latent curve and the goal are
    copies, so that a record of latent curves (replan_loop.CurveLog) does not keep the paths'
    60 kB each alive."""
    path_id, based_on, n_path, n_latent, n_goal = (int(v) for v in flat[[0, 1, 5, 6, 7]])
    start_s, join_s, ms = flat[2:5].tolist()
    if len(flat) != HEADER + n_path + 2 * n_latent + n_goal:
        raise ValueError(f"a packed answer of {len(flat)} numbers does not match its header")
    k = HEADER + n_path
    path = PosePath.from_array(flat[HEADER:k], limits) if n_path else None
    latent = flat[k : k + 2 * n_latent].reshape(n_latent, 2).copy() if n_latent else None
    goal = flat[k + 2 * n_latent :].copy() if n_goal else None
    return PlanAnswer(path_id, based_on, start_s, join_s, path, ms, latent, goal)
