"""Time the geodesic re-plans of the pour model as the scenarios run them, against the published
approach.

    python bench/planner.py [--replans 1000] [--baseline-replans 20] [--json FILE]

The re-plan (`replan_ms_*`): replanning.replanner.Replanner.replan on the planner a geodesic
scenario builds (app.geodesic_setup: both half-planes' graphs, PATH_SAMPLES poses, the curve's
refinement as a scenario's `path` sets it by default: off), with the scenarios' re-plan
settings, 1 to 4 spheres (5 cm) circling through the demonstrations (two laps over --replans
steps, 10 ms apart: 0.1 m/s at the default 1,000, 0.25 m/s at 400): each
re-plan inflates them, plans with the hard keep-out (the soft metric where that walls the goal
off), and joins the new path onto the one it replaces; the command moves on by a hundredth of
the path between re-plans, along each demonstration's motion from its first pose to its last
in turn. Every re-plan plans (the scenarios' `keep_clear` check, which keeps a clear path
without planning, is off). The same re-plans with the refinement on (`refined_replan_ms_*`, 10
steps). Further figures: one query on one half-plane's graph without the refinement (200 poses,
1-4 spheres of the metric alone, no keep-out), the same on both graphs, and refined. The
baseline, measured in the same run, is the published reference code's approach: a networkx
graph with the same weights, deep-copied per query, re-weighted edge by edge, and networkx
Dijkstra (its search alone: no smoothing or decoding is timed for it).
Goals: re-plan p99 <= 2 ms (1 ms: at the control rate) on one core, speed-up >= 1,000.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: numpy's BLAS single-threaded
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# run as a script, this file's folder comes first on sys.path and its name would shadow the
# `planner` package: look packages up from the project root instead
_BENCH = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _BENCH]

import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402

from app.geodesic_setup import PATH_SAMPLES  # noqa: E402
from controller.robot_config import load_robot_config  # noqa: E402
from geometry.spheres import Spheres  # noqa: E402
from model.checkpoint import load_checkpoint  # noqa: E402
from model.dataset import load_dataset  # noqa: E402
from planner.ambient import ambient_factor  # noqa: E402
from planner.geodesic import GeodesicPlanner  # noqa: E402
from planner.graph_search import warm_up  # noqa: E402
from planner.latent_graph import LatentGraph  # noqa: E402
from planner.numpy_vae import NumpyVAE  # noqa: E402
from replanning.replanner import Replanner, ReplanSettings  # noqa: E402
from sim.scenario import GeodesicPath  # noqa: E402

PRETRAINED = Path(__file__).resolve().parents[1] / "model" / "pretrained"


ETA = 20.0  # the spheres' cost scale of the metric-only re-plans

def networkx_graph(graph: LatentGraph) -> nx.Graph:
    """The obstacle-free graph as networkx holds it (edge attributes: weight, pos, ori, mid)."""
    g = nx.Graph()
    for e, (a, b) in enumerate(graph.edges):
        g.add_edge(int(a), int(b), weight=float(graph.base_weights[e]), pos=graph.pos_part[e],
                   ori=graph.ori_part[e], mid=graph.midpoints[e])  # fmt: skip
    return g


def networkx_shortest(
    base: nx.Graph, graph: LatentGraph, spheres: Spheres, eta: float, s: int, t: int
) -> tuple[list[int], float]:
    """The published approach: copy the graph, re-weight every edge for the obstacles, Dijkstra."""
    g = copy.deepcopy(base)
    if len(spheres):
        for _, _, d in g.edges(data=True):
            a = ambient_factor(d["mid"][None], spheres, np.full(len(spheres), eta))[0]
            d["weight"] = float(np.sqrt(a * d["pos"] + d["ori"]))
    length, path = nx.single_source_dijkstra(g, s, t, weight="weight")
    return path, float(length)


def obstacle_tracks(demo_points: np.ndarray, k: int, n: int, rng) -> list[np.ndarray]:
    """k obstacle centre tracks (n, 3): circles of 8 cm radius about demonstration points."""
    tracks = []
    for _ in range(k):
        c = demo_points[rng.integers(len(demo_points))]
        phase = rng.uniform(0, 2 * np.pi) + np.linspace(0, 4 * np.pi, n)
        tracks.append(c + 0.08 * np.stack([np.cos(phase), np.sin(phase), 0 * phase], 1))
    return tracks


def scenario_replans(
    planner: GeodesicPlanner, queries: list, tracks: list[np.ndarray], count: int
) -> tuple[np.ndarray, dict]:
    """(ms of each of `count` re-plans, the Replanner's counts): motions from each query's
    start to its goal in turn, 1 to 4 of the tracks' spheres each (the tracks sampled 10 ms
    apart), re-planned as the command moves on by a hundredth of the path each time."""
    limits = load_robot_config(None).timing
    settings = ReplanSettings(keep_clear=False)
    times, counts, i, motion = [], {"hard": 0, "soft": 0, "failed": 0}, 0, 0
    while len(times) < count:
        start, goal = queries[motion % len(queries)]
        k = 1 + motion % 4
        motion += 1
        replanner = Replanner(planner, goal, limits, settings)

        def obstacles(i: int, k: int = k) -> Spheres:
            at = np.array([tr[i % len(tr)] for tr in tracks[:k]])
            ahead = np.array([tr[(i + 1) % len(tr)] for tr in tracks[:k]])
            return Spheres(at, (ahead - at) / 0.01, np.zeros_like(at), np.full(k, 0.05))

        replanner.first_path(start, obstacles(i))  # the path the re-plans are joined onto
        s, step = 0.0, replanner.path.length / 100
        while len(times) < count:
            i += 1
            s += step
            t0 = time.perf_counter()
            new = replanner.replan(s, 0.0, obstacles(i))
            ms = 1e3 * (time.perf_counter() - t0)
            if new is None and replanner.path.length - s < settings.finish:
                break  # at the goal: the next motion
            times.append(ms)
            if new is not None:
                replanner.path, s = new, 0.0
        for key in counts:
            counts[key] += getattr(replanner.stats, key)
    return np.array(times), counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replans", type=int, default=1000)
    ap.add_argument("--baseline-replans", type=int, default=20)
    ap.add_argument("--json", type=str, default=None)
    args = ap.parse_args()
    model = load_checkpoint(PRETRAINED / "pour.pt")[0]
    ds = load_dataset(PRETRAINED / "pour.npz")
    vae = NumpyVAE(model)
    t0 = time.perf_counter()
    graph = LatentGraph(vae, size=100)
    build_s = time.perf_counter() - t0
    mirror = LatentGraph(vae, size=100, half=-1)
    # the scenarios' planner (app.geodesic_setup.skill_planner), and the same refined
    steps = GeodesicPath.model_fields["refine_iterations"].default
    scenario = GeodesicPlanner(vae, graph, samples=PATH_SAMPLES, mirror=mirror,
                               refine_iterations=steps)  # fmt: skip
    scenario_refined = GeodesicPlanner(vae, graph, samples=PATH_SAMPLES, mirror=mirror)
    planner = GeodesicPlanner(vae, graph, samples=200, refine_iterations=0)
    refined = GeodesicPlanner(vae, graph, samples=200)  # the queries' default: refined
    both = GeodesicPlanner(vae, graph, samples=200, mirror=mirror, refine_iterations=0)
    warm_up()
    rows = ds.demo_slices()
    rng = np.random.default_rng(0)
    tracks = obstacle_tracks(ds.position, 4, args.replans, rng)
    queries = [(np.r_[ds.position[r[0]], ds.orientation[r[0]]],
                np.r_[ds.position[r[-1]], ds.orientation[r[-1]]]) for r in rows]  # fmt: skip

    def case(i: int) -> tuple[Spheres, np.ndarray, np.ndarray]:
        """Replan i: 1 to 4 obstacles at step i of their tracks, and one demo's end poses."""
        spheres = Spheres.at_rest(np.array([tr[i] for tr in tracks[: 1 + i % 4]]), 0.05)
        return spheres, *queries[i % len(queries)]

    def replan_times(p: GeodesicPlanner) -> np.ndarray:
        times = np.empty(args.replans)
        for i in range(args.replans):
            spheres, start, goal = case(i)
            t0 = time.perf_counter()
            p.set_obstacles(spheres, ETA)
            p.plan(start, goal)
            times[i] = time.perf_counter() - t0
        p.set_obstacles()
        return times

    scenario_replans(scenario, queries, tracks, 10)  # loads what the first re-plans compile
    ms, counts = scenario_replans(scenario, queries, tracks, args.replans)
    scenario.set_obstacles()
    scenario_replans(scenario_refined, queries, tracks, 10)
    ms_scenario_refined = scenario_replans(scenario_refined, queries, tracks, args.replans)[0]
    scenario_refined.set_obstacles()
    ms_plain = 1e3 * replan_times(planner)
    ms_refined = 1e3 * replan_times(refined)  # with the curve's refinement
    ms_both = 1e3 * replan_times(both)  # both half-planes searched (the CLI's default)

    base = networkx_graph(graph)
    base_times = np.empty(args.baseline_replans)
    for i in range(args.baseline_replans):
        spheres, start, goal = case(i)
        t0 = time.perf_counter()
        zs, zg = planner.code(start[:3], start[3:]), planner.code(goal[:3], goal[3:])
        networkx_shortest(base, graph, spheres, ETA, graph.nearest_node(zs), graph.nearest_node(zg))
        base_times[i] = time.perf_counter() - t0

    b50 = 1e3 * float(np.median(base_times))
    out = {
        "graph_build_s": build_s,
        "replans": args.replans,
        "replan_ms_p50": float(np.percentile(ms, 50)),
        "replan_ms_p99": float(np.percentile(ms, 99)),
        "replan_ms_max": float(ms.max()),
        "replans_hard": counts["hard"],
        "replans_soft": counts["soft"],
        "replans_failed": counts["failed"],
        "baseline_replans": args.baseline_replans,
        "baseline_ms_p50": b50,
        "speedup": b50 / float(np.percentile(ms, 50)),
        "refined_replan_ms_p50": float(np.percentile(ms_scenario_refined, 50)),
        "refined_replan_ms_p99": float(np.percentile(ms_scenario_refined, 99)),
        "plain_replan_ms_p50": float(np.percentile(ms_plain, 50)),
        "plain_replan_ms_p99": float(np.percentile(ms_plain, 99)),
        "both_halves_replan_ms_p50": float(np.percentile(ms_both, 50)),
        "both_halves_replan_ms_p99": float(np.percentile(ms_both, 99)),
        "plain_refined_replan_ms_p50": float(np.percentile(ms_refined, 50)),
        "plain_refined_replan_ms_p99": float(np.percentile(ms_refined, 99)),
    }
    print(f"planner, pour model, 100 x 100 graph built in {build_s:.2f} s; one core")
    print(
        f"  re-plan as the scenarios run it (1-4 spheres, hard keep-out or soft, both halves, "
        f"joined): p50 {out['replan_ms_p50']:.2f} ms  p99 "
        f"{out['replan_ms_p99']:.2f} ms  max {out['replan_ms_max']:.2f} ms   (goal p99 <= 2 ms;"
        f" hard {counts['hard']}, soft {counts['soft']}, failed {counts['failed']})"
    )
    print(
        f"  the same with the curve's refinement (10 steps): p50 "
        f"{out['refined_replan_ms_p50']:.2f} ms  p99 {out['refined_replan_ms_p99']:.2f} ms"
    )
    print(f"  one query, one half's graph, metric only, unrefined (re-weight, search, smooth, "
          f"decode 200): p50 {out['plain_replan_ms_p50']:.2f} ms  p99 "
          f"{out['plain_replan_ms_p99']:.2f} ms")  # fmt: skip
    print(
        f"  the same, searching both half-planes' graphs: p50 "
        f"{out['both_halves_replan_ms_p50']:.2f} ms  p99 {out['both_halves_replan_ms_p99']:.2f} ms"
    )
    print(
        f"  the same query refined (planner.curve_refine, 10 steps): p50 "
        f"{out['plain_refined_replan_ms_p50']:.2f} ms  p99 "
        f"{out['plain_refined_replan_ms_p99']:.2f} ms"
    )
    print(
        f"  baseline (networkx, deep copy per query, {args.baseline_replans} replans): p50 "
        f"{b50:.1f} ms; speed-up of the re-plan {out['speedup']:.0f}x   (goal >= 1,000x)"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
