"""A scenario campaign: N scenarios drawn around a skill (app.scenario_draw), each run in
lock-step on a core of its own (or on a Ray cluster), reduced to one table row each
(app.campaign_run), with a summary (`campaign.json`) and a figure.

Folder written (`--out`): `scenarios/<name>.yaml` (every drawn scenario, replayable with
`run-controller --scenario`), `runs/<name>/summary.json`, `campaign.csv` (one row per run),
`campaign.json` and `campaign.png` (clearance and goal error against the fastest obstacle speed
near the arm, one dot per run).
"""

from __future__ import annotations

import csv
import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from tqdm import tqdm

from app.job_pool import run_jobs
from model.atomic_file import atomic_target

# m/s: the obstacle speed up to which the controller keeps the margin (docs/safety.md says why)
GUARANTEED_SPEED = 0.25
UNSAFE_SLACK = 0.002  # m: a run is unsafe below margin - this

COLUMNS = (
    "index", "name", "scenario", "seed", "skill", "start_kind", "obstacles", "motions",
    "liveness", "guaranteed", "outcome", "min_clearance_m", "collisions", "table_contacts",
    "position_limit_steps", "velocity_limit_steps", "torque_limit_steps",
    "limit_steps_after_contact", "qp_fallbacks",
    "qp_relaxed", "qp_braked", "qp_max_iter", "qp_infeasible", "goal_reached", "goal_occupied",
    "stop_reason", "held_at", "goal_error_m",
    "goal_error_deg", "time_to_goal_s", "goal_arrived_s", "duration_s", "safety_margin_m",
    "fastest_obstacle_speed_near_arm", "outpaces_arm", "retreat_speed_min", "step_us_max", "reason",
)  # fmt: skip


def skill_world(skill: str):
    """The shipped skill's dataset and obstacle-free planner, with the robot (for the draws)."""
    from app.geodesic_setup import PATH_SAMPLES
    from app.model_cli import PRETRAINED_DIR
    from app.scenario_draw import SkillWorld
    from controller.robot_config import load_robot_config
    from controller.robot_model import build_robot_model
    from model.checkpoint import load_checkpoint
    from model.config_io import ConfigError
    from model.dataset import load_dataset
    from model.manifold_tolerance import ManifoldTolerance
    from planner.geodesic import GeodesicPlanner
    from planner.latent_graph import LatentGraph
    from planner.numpy_vae import NumpyVAE

    model_file = PRETRAINED_DIR / f"{skill}.pt"
    if not model_file.exists():
        shipped = sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))
        raise ConfigError(f"--skill: no shipped skill {skill!r} (have {shipped})")
    model, spec, report = load_checkpoint(model_file)
    if (spec.position_dim, spec.orientation_dim) != (3, 4):
        raise ConfigError(f"--skill: {skill!r} is not a robot skill (3-D positions)")
    try:
        tolerance = ManifoldTolerance.of(report, model)
    except ValueError as exc:
        raise ConfigError(f"{model_file}: {exc}") from None
    vae = NumpyVAE(model)
    planner = GeodesicPlanner(vae, LatentGraph(vae), samples=PATH_SAMPLES,
                              off_manifold=tolerance.warn,
                              mirror=LatentGraph(vae, half=-1))  # fmt: skip
    cfg = load_robot_config(None)
    seed = spec.demos.get("ik_seed") if isinstance(spec.demos, dict) else None
    ik_seed = None if seed is None else np.array(seed, float)
    ds = load_dataset(PRETRAINED_DIR / f"{skill}.npz")
    return SkillWorld(skill, ds, planner, cfg, build_robot_model(cfg), ik_seed)


def draw_campaign(world, runs: int, seed: int, out: Path, first: int = 0) -> list[dict]:
    """Draw scenarios first .. first + runs - 1 and write each as out/scenarios/<name>.yaml.
    Returns one job per run: the file, the run seed, the obstacle-free path, what was drawn and
    the robot configuration the draws used (every run uses that one, written to out/robot.yaml:
    an edit of the robot file while a campaign runs does not reach it)."""
    from app.scenario_draw import draw_scenario
    from sim.scenario import Scenario

    skill = world.skill
    folder = out / "scenarios"
    folder.mkdir(parents=True, exist_ok=True)
    robot = world.cfg.model_dump(mode="json")
    with atomic_target(out / "robot.yaml", ".yaml") as tmp:
        Path(tmp).write_text(yaml.safe_dump(robot, sort_keys=False, width=100))
    jobs = []
    for index in range(first, first + runs):
        sc, drawn = draw_scenario(world, seed, index)
        Scenario.model_validate(sc)  # a drawn scenario is a valid one, or this is a bug
        file = folder / f"{sc['name']}.yaml"
        with atomic_target(file, ".yaml") as tmp:
            Path(tmp).write_text(
                f"# drawn by `geoskill campaign --skill {skill} --seed {seed}` (run {index}); "
                f"replay: run-controller --scenario {file.name}\n"
                + yaml.safe_dump(sc, sort_keys=False, default_flow_style=None, width=100)
            )
        free, sweep = drawn.pop("free_path"), drawn.pop("free_sweep")
        jobs.append({"index": index, "file": str(file), "seed": index, "free_path": free,
                     "free_sweep": sweep,
                     "robot": robot, "start_kind": drawn["start_kind"],
                     "motions": "+".join(o["motion"] for o in drawn["obstacles"])})  # fmt: skip
    return jobs


def job_row(job: dict, out: str) -> dict[str, Any]:
    """Run one drawn scenario (a job of draw_campaign) into `out`/runs: its table row."""
    from app.campaign_run import run_one

    name = Path(job["file"]).stem
    row = run_one(job["file"], job["seed"], str(Path(out) / "runs" / name), job["free_path"],
                  GUARANTEED_SPEED, job.get("robot"), job.get("free_sweep"))  # fmt: skip
    row.update(index=job["index"], start_kind=job["start_kind"], motions=job["motions"])
    return row


def summarise_campaign(rows: list[dict], guaranteed_speed: float = GUARANTEED_SPEED) -> dict:
    """campaign.json: counts by class and the invariants the campaign checks."""

    def rate(sel: list[dict]) -> float | None:
        return None if not sel else sum(r["goal_reached"] for r in sel) / len(sel)

    def arrived(sel: list[dict]) -> float | None:
        return None if not sel else sum(r.get("goal_arrived_s") is not None for r in sel) / len(sel)

    def reasons(sel: list[dict]) -> dict[str, int]:
        stopped = Counter(r.get("stop_reason") or "unknown" for r in sel if not r["goal_reached"])
        return dict(sorted(stopped.items()))

    ran = [r for r in rows if r["outcome"] != "refused"]
    guaranteed = [r for r in ran if r["guaranteed"]]
    unsafe = [r for r in guaranteed if _unsafe(r)]
    transient = [r for r in ran if r["liveness"] == "transient"]
    parked = [r for r in ran if r["liveness"] == "parked"]
    free = [r for r in transient if not r.get("goal_occupied")]
    free_parked = [r for r in parked if not r.get("goal_occupied")]
    outcomes: dict[str, int] = {}
    for r in rows:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    clear = [r["min_clearance_m"] for r in ran if r["min_clearance_m"] is not None]
    return {
        "runs": len(rows),
        "refused_runs": len(rows) - len(ran),
        "guaranteed_speed_m_s": guaranteed_speed,
        "guaranteed_runs": len(guaranteed),
        "guaranteed_unsafe_runs": len(unsafe),
        "unguaranteed_unsafe_runs": sum(_unsafe(r) for r in ran if not r["guaranteed"]),
        # runs with a sphere that closed on the arm faster than any joint motion could retreat
        "outpaced_runs": sum(bool(r.get("outpaces_arm")) for r in ran),
        "limit_violation_runs": sum(r["outcome"] == "limit_violation" for r in ran),
        # runs whose only limit steps came while or just after an obstacle hit the arm
        "pushed_past_limit_runs": sum(
            r["outcome"] != "limit_violation" and r["limit_steps_after_contact"] > 0 for r in ran
        ),
        "transient_runs": len(transient),
        "parked_runs": len(parked),
        "goal_reached_transient": rate(transient),
        "goal_reached_parked": rate(parked),
        # the share that came to the goal at some time, whether they stayed there or not
        "goal_arrived_transient": arrived(transient),
        "goal_arrived_parked": arrived(parked),
        # why the runs that did not reach the goal stopped short (campaign_run.stop_reason)
        "stopped_transient": reasons(transient),
        "stopped_parked": reasons(parked),
        # of the transient runs that stopped short, the link a sphere held at the end
        # (campaign_run.held_at; "none": no sphere within the margin + 1 cm of a link)
        "held_at_transient": dict(sorted(Counter(
            r.get("held_at") or "none" for r in transient if not r["goal_reached"]).items())),
        # of the transient runs, those whose goal no sphere occupied at the end
        # (campaign_run.goal_occupied), and the share of them that reached it
        "goal_free_transient_runs": len(free),
        "goal_reached_transient_goal_free": rate(free),
        "goal_arrived_transient_goal_free": arrived(free),
        # and of the parked: a goal occupied at the end no controller could have held, so the
        # goal-free share bounds the parked runs' goal rate
        "goal_free_parked_runs": len(free_parked),
        "goal_arrived_parked_goal_free": arrived(free_parked),
        "outcomes": outcomes,
        "min_clearance_m": min(clear) if clear else None,
        "qp_fallbacks": sum(r["qp_fallbacks"] for r in ran),
        "qp_max_iter": sum(r["qp_max_iter"] for r in ran),
        "qp_braked": sum(r["qp_braked"] for r in ran),
        "step_us_max": max((r["step_us_max"] for r in ran), default=None),
        "worst_runs": [r["name"] for r in sorted(ran, key=_badness)[:3]],
    }


def _unsafe(r: dict) -> bool:
    """A collision (obstacle or table) or a clearance below the margin less UNSAFE_SLACK."""
    c = r["min_clearance_m"]
    return (r["collisions"] > 0 or r["table_contacts"] > 0
            or (c is not None and c < r["safety_margin_m"] - UNSAFE_SLACK))  # fmt: skip


def _badness(r: dict) -> tuple:
    """Sort key, worst first: violations, collisions, then the smallest clearance."""
    c = r["min_clearance_m"]
    return (-(r["position_limit_steps"] + r["velocity_limit_steps"] + r["torque_limit_steps"]),
            -r["collisions"], np.inf if c is None else c)  # fmt: skip


def write_table(rows: list[dict], file: Path) -> None:
    with atomic_target(file, ".csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in sorted(rows, key=lambda r: (r["skill"], r["index"])):
            w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in COLUMNS})


def read_table(file: Path) -> list[dict]:
    """Rows of a campaign.csv (numbers and booleans parsed back), to merge campaigns."""
    ints = {"index", "seed", "obstacles", "collisions", "table_contacts", "position_limit_steps",
            "velocity_limit_steps", "torque_limit_steps", "limit_steps_after_contact",
            "qp_fallbacks", "qp_relaxed",
            "qp_braked", "qp_max_iter", "qp_infeasible"}  # fmt: skip
    floats = {"min_clearance_m", "goal_error_m", "goal_error_deg", "time_to_goal_s",
              "goal_arrived_s", "duration_s", "safety_margin_m", "fastest_obstacle_speed_near_arm",
              "retreat_speed_min", "step_us_max"}  # fmt: skip
    rows = []
    with open(file, newline="") as f:
        for raw in csv.DictReader(f):
            r: dict[str, Any] = dict(raw)
            for k in ints:
                r[k] = int(r[k]) if r.get(k) not in (None, "") else 0
            for k in floats:
                r[k] = float(r[k]) if r.get(k) not in (None, "") else None
            for k in ("guaranteed", "goal_reached", "outpaces_arm", "goal_occupied"):
                r[k] = r.get(k) == "True"
            rows.append(r)
    return rows


def campaign_figure(rows: list[dict], file: Path, guaranteed_speed: float) -> None:
    """Clearance and goal error against the fastest obstacle speed near the arm, a dot a run;
    a ring around the goal error of each run whose goal a sphere occupied at the end."""
    from matplotlib.figure import Figure

    ran = [r for r in rows if r["outcome"] != "refused"]
    fig = Figure(figsize=(10, 4), constrained_layout=True)
    ax1, ax2 = fig.subplots(1, 2)
    colour = {"reached": "tab:green", "stopped_short": "tab:orange", "below_margin": "tab:red",
              "collision": "black", "limit_violation": "tab:purple"}  # fmt: skip
    for out, c in colour.items():
        sel = [r for r in ran if r["outcome"] == out]
        if not sel:
            continue
        v = [r["fastest_obstacle_speed_near_arm"] for r in sel]
        clear = [np.nan if r["min_clearance_m"] is None else 1e3 * r["min_clearance_m"]
                 for r in sel]  # fmt: skip
        ax1.scatter(v, clear, s=12, c=c, label=f"{out} ({len(sel)})")
        ax2.scatter(v, [1e3 * r["goal_error_m"] for r in sel], s=12, c=c)
    occupied = [r for r in ran if r.get("goal_occupied")]
    if occupied:
        ax2.scatter([r["fastest_obstacle_speed_near_arm"] for r in occupied],
                    [1e3 * r["goal_error_m"] for r in occupied], s=40, facecolors="none",
                    edgecolors="tab:blue", lw=0.8,
                    label=f"goal occupied at the end ({len(occupied)})")  # fmt: skip
        ax2.legend(fontsize=7)
    for ax in (ax1, ax2):
        ax.axvline(guaranteed_speed, color="grey", ls=":", lw=1)
        ax.set_xlabel("fastest obstacle speed near the arm (m/s)")
    ax1.axhline(30.0, color="red", ls="--", lw=1)
    ax1.set_ylabel("smallest link-obstacle distance (mm)")
    ax1.set_ylim(bottom=min(0.0, ax1.get_ylim()[0]), top=min(ax1.get_ylim()[1], 200.0))
    ax1.legend(fontsize=7)
    ax2.set_yscale("symlog", linthresh=10.0)
    ax2.axhline(10.0, color="red", ls="--", lw=1)
    ax2.set_ylabel("goal position error (mm)")
    fig.suptitle(f"campaign: {len(ran)} runs; dotted: the guaranteed speed")
    with atomic_target(file, ".png") as tmp:
        fig.savefig(tmp, dpi=100)


def run_campaign(world, runs: int, seed: int, out: Path, workers: int = 2,
                 ray_address: str | None = None, progress: bool = True,
                 on_row: Callable[[dict], None] | None = None) -> dict:  # fmt: skip
    """Draw, run and summarise a campaign of `world`'s skill (skill_world) into `out`; returns
    campaign.json's content. campaign.csv is rewritten as each run finishes; on Ctrl-C the
    finished runs' outputs are written (`interrupted` in campaign.json) and CampaignInterruptedError
    is raised."""
    skill = world.skill
    jobs = draw_campaign(world, runs, seed, out)
    rows_iter = run_jobs(job_row, jobs, str(out), workers=workers, ray_address=ray_address)
    rows: list[dict] = []
    try:
        for row in tqdm(rows_iter, total=len(jobs), desc=f"campaign {skill}", unit="run",
                        disable=not progress):  # fmt: skip
            rows.append(row)
            write_table(rows, out / "campaign.csv")  # the finished runs survive a lost session
            if on_row is not None:
                on_row(row)
    except KeyboardInterrupt:
        rows_iter.close()
        if rows:
            write_outputs(rows, out, {"skill": skill, "seed": seed, "interrupted": True,
                                      "runs_drawn": len(jobs)})  # fmt: skip
        raise CampaignInterruptedError(len(rows), len(jobs)) from None
    return write_outputs(rows, out, {"skill": skill, "seed": seed})


class CampaignInterruptedError(Exception):
    """Ctrl-C during a campaign: the finished runs' outputs are written."""

    def __init__(self, done: int, drawn: int) -> None:
        super().__init__(f"interrupted after {done} of {drawn} runs")
        self.done, self.drawn = done, drawn


def write_outputs(rows: list[dict], out: Path, extra: dict | None = None) -> dict:
    """campaign.csv, campaign.json (returned) and campaign.png of `rows` into `out`."""
    write_table(rows, out / "campaign.csv")
    summary = summarise_campaign(rows)
    summary.update(extra or {})
    with atomic_target(out / "campaign.json", ".json") as tmp:
        Path(tmp).write_text(json.dumps(summary, indent=2) + "\n")
    campaign_figure(rows, out / "campaign.png", GUARANTEED_SPEED)
    return summary
