"""Training a skill's VAE with several seeds and choosing one by how it does on demonstrations it
was not trained on (`geoskill train --seeds`).

For each seed, one model is trained on every demonstration (the candidate that ships) and one
per fold without that fold's demonstrations (by default one demonstration a fold: leave one
demo out; `folds` groups the demos round-robin into fewer, to bound the cost). Each fold's
model is measured on the demonstrations it did not see, two ways:

- reconstruction: each of the demo's poses through the encoder mean and the decoder mean, the
  position and orientation errors averaged over the demo;
- the geodesic between the demo's first and last pose, planned as `geoskill geodesic` plans it
  (planner.geodesic on the fold model's latent graphs, refined), against the demo: the mean
  position and orientation distances after dynamic time warping (planner.path_fidelity).

A seed's score is the mean over the held-out demos of (reconstruction + DTW position error) /
spread + (reconstruction + DTW orientation error in radians), spread being the RMS spread of the
dataset's positions: lengths relative to the skill's size, so that the choice does not depend on
the data's units, and a radian of orientation error weighing as much as an error of the data's
spread. The lowest score wins; every seed's figures go into the chosen checkpoint's report
(`selection`), with each full model's worst DTW on its own demos beside them (what the skill's
acceptance tests judge: a seed can generalise best and still reproduce its own demos worst).
The jobs (seeds x (folds + 1) trainings) run on the local cores or on a Ray cluster
(app.job_pool).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from model.dataset import DemoDataset
from model.skill_config import SkillConfig

CRITERION = ("mean over held-out demos of (reconstruction + geodesic DTW position error) / "
             "RMS spread of the positions + (reconstruction + geodesic DTW orientation error, "
             "rad)")  # fmt: skip
FIGURES = ("recon_pos", "recon_rad", "dtw_pos", "dtw_rad")  # per held-out demo
Candidates = dict[int, tuple[Any, dict[str, Any]]]  # seed -> (full model, its report)


def parse_seeds(text: str) -> list[int]:
    """Seeds written as `0-4`, `0,2,7` or a mix (`0-2,9`); ValueError (one line) otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if m is None:
            raise ValueError(f"seeds must look like 0-4 or 0,2,7 (got {text!r})")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise ValueError(f"seed range {lo}-{hi} runs backwards")
        seeds.extend(range(lo, hi + 1))
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"a seed is named twice in {text!r}")
    return seeds


def demo_folds(n_demos: int, folds: int | None = None) -> list[list[int]]:
    """The demos (by position in demo order) of each fold: `folds` groups, round-robin (None:
    one demo each)."""
    k = n_demos if folds is None else int(folds)
    if not 2 <= k <= n_demos:
        raise ValueError(f"folds must be between 2 and the {n_demos} demos (got {k})")
    return [list(range(i, n_demos, k)) for i in range(k)]


def subset(ds: DemoDataset, demos: list[int], keep: bool) -> DemoDataset:
    """The dataset with only (keep) or without (not keep) the demos at these positions of
    demo_slices()."""
    ids = np.unique(ds.demo)[demos]
    rows = np.isin(ds.demo, ids) == keep
    return DemoDataset(ds.position[rows], ds.orientation[rows], ds.demo[rows], ds.time[rows],
                       None if ds.group is None else ds.group[rows])  # fmt: skip


def demo_figures(model, ds: DemoDataset, demos: list[int]) -> list[dict[str, float]]:
    """FIGURES of a model on the demos (positions in demo_slices()): held out from its training
    (the criterion's), or its own (what the acceptance tests judge); the DTW distances are inf
    where the planner finds no geodesic between a demo's ends."""
    from model.training import reconstruction_errors
    from planner.geodesic import GeodesicPlanner, PlanningError
    from planner.latent_graph import LatentGraph
    from planner.numpy_vae import NumpyVAE
    from planner.path_fidelity import dtw_distances

    vae = NumpyVAE(model)
    planner = GeodesicPlanner(vae, LatentGraph(vae), mirror=LatentGraph(vae, half=-1))
    planner.set_obstacles()
    slices = ds.demo_slices()
    out = []
    for k in demos:
        x, q = ds.position[slices[k]], ds.orientation[slices[k]]
        pos_err, deg_err = reconstruction_errors(model, x, q)
        try:
            geo = planner.plan(np.r_[x[0], q[0]], np.r_[x[-1], q[-1]], warn=False)
            dtw_pos, dtw_deg = dtw_distances(geo.position, geo.orientation, x, q)
        except PlanningError:  # no geodesic between the demo's ends: the worst there is
            dtw_pos = dtw_deg = math.inf
        out.append({"demo": int(k), "recon_pos": float(pos_err.mean()),
                    "recon_rad": math.radians(float(deg_err.mean())), "dtw_pos": dtw_pos,
                    "dtw_rad": math.radians(dtw_deg)})  # fmt: skip
    return out


def spread(ds: DemoDataset) -> float:
    """The RMS spread of the positions about their mean (the training's own normalisation)."""
    return float(np.sqrt(np.mean(ds.position.var(0)))) or 1.0


def score(figures: list[dict[str, float]], size: float) -> float:
    """The criterion (CRITERION) of one seed's held-out figures; lower is better."""
    return float(np.mean([(f["recon_pos"] + f["dtw_pos"]) / size + f["recon_rad"] + f["dtw_rad"]
                          for f in figures]))  # fmt: skip


@dataclass(frozen=True)
class Job:
    """One training of the selection: `seed` without the demos of fold `fold` (None: on all)."""

    seed: int
    fold: int | None
    held_out: tuple[int, ...] = ()


def run_job(job: Job, ds: DemoDataset, skill: SkillConfig, epochs: int | None) -> dict[str, Any]:
    """Train one job's model (module-level: a worker process or a Ray task runs it). The fold
    models come back as their held-out figures, the full model as itself and its report."""
    from model.training import train

    data = ds if job.fold is None else subset(ds, list(job.held_out), keep=False)
    model, report = train(data, skill, epochs, job.seed, progress=False)
    if job.fold is None:  # measured on its own demos too: what the acceptance tests judge
        own = demo_figures(model, ds, list(range(ds.n_demos)))
        return {"job": job, "model": model, "report": report, "own": own}
    return {"job": job, "figures": demo_figures(model, ds, list(job.held_out))}


def selection_jobs(seeds: list[int], folds: list[list[int]]) -> list[Job]:
    """Every seed's full training and fold trainings, the full ones first."""
    return [Job(s, None) for s in seeds] + [Job(s, i, tuple(f)) for s in seeds
                                            for i, f in enumerate(folds)]  # fmt: skip


def summarise(results: list[dict[str, Any]], ds: DemoDataset, folds: list[list[int]]
              ) -> tuple[int, dict[str, Any]]:  # fmt: skip
    """(the chosen seed, the `selection` entry of its report) from every job's result. Beside
    each seed's held-out figures, its full model's worst geodesic DTW on the demos it was
    trained on (`own_worst_dtw_pos`, `own_worst_dtw_rad`), which the criterion does not use."""
    size = spread(ds)
    per_seed: dict[int, list[dict[str, float]]] = {}
    own: dict[int, list[dict[str, float]]] = {}
    for r in results:
        if "figures" in r:
            per_seed.setdefault(r["job"].seed, []).extend(r["figures"])
        if "own" in r:
            own[r["job"].seed] = r["own"]
    table = {}
    for seed, figs in sorted(per_seed.items()):
        figs = sorted(figs, key=lambda f: f["demo"])
        means = {k: float(np.mean([f[k] for f in figs])) for k in FIGURES}
        table[str(seed)] = {"score": score(figs, size), **means,
                            "worst_dtw_pos": max(f["dtw_pos"] for f in figs),
                            "worst_dtw_rad": max(f["dtw_rad"] for f in figs)}  # fmt: skip
        if seed in own:
            table[str(seed)].update(own_worst_dtw_pos=max(f["dtw_pos"] for f in own[seed]),
                                    own_worst_dtw_rad=max(f["dtw_rad"] for f in own[seed]))
    chosen = min(per_seed, key=lambda s: (table[str(s)]["score"], s))
    return chosen, {"criterion": CRITERION, "spread": size, "folds": len(folds),
                    "chosen_seed": chosen, "seeds": table}  # fmt: skip


def format_selection(selection: dict[str, Any]) -> str:
    """The table printed after a selection: one line per seed, the chosen marked."""
    lines = [f"held-out figures ({selection['folds']} folds; lengths in the data's units, "
             f"the score divides them by the spread {selection['spread']:.4g}):"]  # fmt: skip
    for seed, t in selection["seeds"].items():
        mark = "  <- chosen" if int(seed) == selection["chosen_seed"] else ""
        lines.append(
            f"  seed {seed}: score {t['score']:.4f}  reconstruction {t['recon_pos']:.4g} / "
            f"{math.degrees(t['recon_rad']):.2f} deg  geodesic DTW {t['dtw_pos']:.4g} / "
            f"{math.degrees(t['dtw_rad']):.2f} deg (worst {t['worst_dtw_pos']:.4g} / "
            f"{math.degrees(t['worst_dtw_rad']):.2f} deg){own_worst(t)}{mark}"
        )
    return "\n".join(lines)


def own_worst(t: dict[str, float]) -> str:
    """`; on its own demos worst ...` for a seed's table entry that has those figures."""
    if "own_worst_dtw_pos" not in t:
        return ""
    return (f"; on its own demos, worst {t['own_worst_dtw_pos']:.4g} / "
            f"{math.degrees(t['own_worst_dtw_rad']):.2f} deg")


def select(ds: DemoDataset, skill: SkillConfig, seeds: list[int], folds: list[list[int]],
           epochs: int | None = None, workers: int = 2, ray_address: str | None = None,
           progress: bool = True) -> tuple[Any, dict[str, Any], Candidates]:  # fmt: skip
    """Train every seed (selection_jobs) on `workers` local processes or on the Ray cluster at
    `ray_address`; returns the chosen seed's full model, its training report with the
    `selection` entry (summarise), and every seed's full model and report (the same entry)."""
    from tqdm import tqdm

    from app.job_pool import run_jobs

    jobs = selection_jobs(seeds, folds)
    results = list(tqdm(run_jobs(run_job, jobs, ds, skill, epochs, workers=workers,
                                 ray_address=ray_address),
                        total=len(jobs), desc=f"train {skill.name}, {len(seeds)} seeds",
                        unit="model", disable=not progress))  # fmt: skip
    chosen, selection = summarise(results, ds, folds)
    every = {r["job"].seed: (r["model"], {**r["report"], "selection": selection})
             for r in results if "model" in r}  # fmt: skip
    return (*every[chosen], every)
