"""`geoskill geodesic`: plan one geodesic on a trained skill; write it and, optionally, its figure.

    geoskill geodesic --model MODEL.pt --start "v1,v2,..." --goal "v1,v2,..."
        [--obstacle "x,y,z,r,eta"]... [--via "v1,..."]... [--hard [--clearance 0.01]]
        [--grid 100] [--samples 200] --out PATH.npz [--plot FIG.png]

A pose is P + Q numbers: position (m), then the unit quaternion, w first (3 + 4 for the robot,
2 + 3 for the toy). PATH.npz holds position (N,P), orientation (N,Q), latent (N,2), length (the
Riemannian length), arc_length (N,) and graph_length. Bad input gets one line naming the argument
and the reason, exit code 2, and no output file.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from sim.cli_parser import EXIT_BAD_INPUT, OneLineParser
from sim.model_cli import PRETRAINED_DIR


class ArgumentError(ValueError):
    """One line naming the argument and why it is refused."""


def _numbers(arg: str, text: str, count: int | None = None) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.replace(" ", "").split(",") if v != ""])
    except ValueError:
        raise ArgumentError(f"{arg}: {text!r} is not a comma-separated list of numbers") from None
    if count is not None and len(values) != count:
        raise ArgumentError(f"{arg}: needs {count} values, got {len(values)} ({text!r})")
    if not np.all(np.isfinite(values)):
        raise ArgumentError(f"{arg}: values must be finite ({text!r})")
    return values


def geodesic_main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="geoskill geodesic", description="Plan a geodesic on a trained skill.")
    p.add_argument("--model", type=Path, required=True, help="checkpoint (.pt)")
    p.add_argument("--start", required=True, help="start pose: position, then quaternion (w first)")
    p.add_argument("--goal", required=True, help="goal pose, as --start")
    p.add_argument("--via", action="append", default=[], help="a via pose (repeatable, in order)")
    p.add_argument("--obstacle", action="append", default=[],
                   help="sphere 'x,y,z,r,eta' (P centre values; repeatable)")  # fmt: skip
    p.add_argument(
        "--hard",
        action="store_true",
        help="also cut the graph within each obstacle's radius plus --clearance",
    )
    p.add_argument(
        "--clearance",
        type=float,
        default=0.01,
        help="metres kept beyond each radius in --hard mode (default 0.01)",
    )
    p.add_argument("--grid", type=int, default=100, help="graph size G (G x G nodes)")
    p.add_argument("--samples", type=int, default=200, help="poses along the geodesic")
    p.add_argument("--out", type=Path, required=True, help="path file to write (.npz)")
    p.add_argument("--plot", type=Path, default=None, help="figure to write (.png)")
    args = p.parse_args(argv)
    prog = "geoskill geodesic"
    from model.checkpoint import CheckpointError, load_checkpoint

    try:
        if args.out.suffix != ".npz":
            raise ArgumentError(f"--out: {args.out}: must end in .npz")
        if args.plot is not None and args.plot.suffix != ".png":
            raise ArgumentError(f"--plot: {args.plot}: must end in .png")
        if not 10 <= args.grid <= 1000:
            raise ArgumentError(f"--grid: must be between 10 and 1000 (got {args.grid})")
        if not (args.clearance >= 0 and math.isfinite(args.clearance)):
            raise ArgumentError(f"--clearance: must be non-negative (got {args.clearance})")
        if args.samples < 2:
            raise ArgumentError(f"--samples: must be at least 2 (got {args.samples})")
        model, skill, _ = load_checkpoint(args.model)
        P, Q = model.position_dim, model.orientation_dim
        start = _numbers("--start", args.start, P + Q)
        goal = _numbers("--goal", args.goal, P + Q)
        via = [_numbers("--via", v, P + Q) for v in args.via]
        spheres = [_sphere(o, P) for o in args.obstacle]
    except (ArgumentError, CheckpointError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from planner.geodesic import GeodesicPlanner, PlanningError
    from planner.latent_graph import LatentGraph
    from planner.numpy_vae import NumpyVAE

    vae = NumpyVAE(model)
    planner = GeodesicPlanner(vae, LatentGraph(vae, size=args.grid), samples=args.samples,
                              mirror=LatentGraph(vae, size=args.grid, half=-1))  # fmt: skip
    planner.set_obstacles(spheres, hard=args.hard, clearance=args.clearance)
    try:
        geo = planner.plan(start, goal, via)
    except PlanningError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for w in geo.warnings:
        print(f"{prog}: warning: {w}", file=sys.stderr)
    _write_path(args.out, geo)
    msg = (f"wrote {args.out}: {len(geo.position)} poses, TCP path {geo.arc_length[-1]:.3f} m, "
           f"Riemannian length {geo.length:.3f}")  # fmt: skip
    if args.plot is not None:
        _plot(args.plot, model, skill.name, geo.latent, spheres)
        msg += f"; figure {args.plot}"
    print(msg)
    return 0


def _sphere(text: str, P: int):
    from planner.ambient import Sphere

    v = _numbers("--obstacle", text, P + 2)
    try:
        return Sphere(tuple(v[:P]), float(v[P]), float(v[P + 1]))
    except ValueError as exc:
        raise ArgumentError(f"--obstacle: {text!r}: {exc}") from None


def _write_path(out: Path, geo) -> None:
    from model.atomic_file import atomic_target

    with atomic_target(out, suffix=".npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, position=geo.position, orientation=geo.orientation, latent=geo.latent,
                 length=np.float64(geo.length), arc_length=geo.arc_length,
                 graph_length=np.float64(geo.graph_length))  # fmt: skip


def _plot(out: Path, model, skill_name: str, latent: np.ndarray, spheres) -> None:
    from model.dataset import load_dataset
    from model.metric import Obstacles
    from model.plots import plot_geodesic

    ds = load_dataset(PRETRAINED_DIR / f"{skill_name}.npz")
    obstacles = None
    if spheres:
        obstacles = Obstacles.of([s.centre for s in spheres], [s.radius for s in spheres],
                                 [s.eta for s in spheres])  # fmt: skip
    plot_geodesic(model, ds, latent, out, obstacles, title=f"{skill_name}: geodesic")
