"""`geoskill geodesic`: plan one geodesic on a trained skill; write it and, optionally, its figure.

    geoskill geodesic --model MODEL.pt --start "v1,v2,..." --goal "v1,v2,..."
        [--obstacle "x,y,z,r,eta"]... [--via "v1,..."]... [--hard [--clearance 0.01]]
        [--grid 100] [--samples 200] [--refine 10] --out PATH.npz [--plot FIG.png]

A pose is P + Q numbers: position (m), then the unit quaternion, w first (3 + 4 for the robot,
2 + 3 for the toy). PATH.npz holds position (N,P), orientation (N,Q), latent (N,2), length (the
Riemannian length), arc_length (N,) and graph_length. Bad input gets one line naming the argument
and the reason, exit code 2, and no output file.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, attach_values, output_problem
from app.model_cli import PRETRAINED_DIR

# a decimal number (nan and inf are read, to be refused as not finite); no `1_0`, no other digits
NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(nan|inf|infinity)", re.I | re.A)
MAX_SAMPLES = 100_000
MAX_REFINE = 1000


class ArgumentError(ValueError):
    """One line naming the argument and why it is refused."""


def _numbers(arg: str, text: str, count: int | None = None) -> np.ndarray:
    items = [v.strip() for v in text.split(",")]
    if items == [""]:
        items = []
    for v in items:
        if not NUMBER.fullmatch(v):
            what = "an empty value" if v == "" else f"{v!r} is not a number"
            raise ArgumentError(f"{arg}: {text!r}: {what} (expected comma-separated numbers)")
    values = np.array([float(v) for v in items])
    if count is not None and len(values) != count:
        raise ArgumentError(f"{arg}: needs {count} values, got {len(values)} ({text!r})")
    if not np.all(np.isfinite(values)):
        raise ArgumentError(f"{arg}: values must be finite ({text!r})")
    return values


def _pose(arg: str, text: str, P: int, Q: int) -> np.ndarray:
    """A pose argument: P + Q numbers, a unit quaternion, inside the workspace (robot skills)."""
    from app.pose_checks import workspace_problem

    v = _numbers(arg, text, P + Q)
    n = float(np.linalg.norm(v[P:]))
    if abs(n - 1.0) > 1e-3:
        raise ArgumentError(f"{arg}: the quaternion must have unit length (norm {n:.4g})")
    if P == 3 and (why := workspace_problem(v[:3])) is not None:
        raise ArgumentError(f"{arg}: {why}")
    return v


def geodesic_main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="geoskill geodesic", description="Plan a geodesic on a trained skill.")
    p.add_argument("--model", type=Path, required=True, help="checkpoint (.pt)")
    p.add_argument("--start", required=True, help="start pose: position, then quaternion (w first)")
    p.add_argument("--goal", required=True, help="goal pose, as --start")
    p.add_argument("--via", action="append", default=[], help="a via pose (repeatable, in order)")
    p.add_argument("--obstacle", action="append", default=[],
                   help="sphere 'x,y,z,r,eta' (P centre values; repeatable); soft: an eta of "
                        "1e6-1e7 keeps the path out of it, --hard guarantees that")  # fmt: skip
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
    p.add_argument(
        "--refine",
        type=int,
        default=None,
        help="steps refining the smoothed graph path into a discrete geodesic (0: none; "
        "default: the planner's, 10)",
    )
    p.add_argument("--out", type=Path, required=True, help="path file to write (.npz)")
    p.add_argument("--plot", type=Path, default=None, help="figure to write (.png)")
    pose_options = ("--start", "--goal", "--via", "--obstacle")
    args = p.parse_args(attach_values(list(sys.argv[1:] if argv is None else argv), pose_options))
    prog = "geoskill geodesic"
    from model.checkpoint import CheckpointError, load_checkpoint
    from model.manifold_tolerance import ManifoldTolerance

    try:
        if why := output_problem("--out", args.out, ".npz"):
            raise ArgumentError(why)
        if args.plot is not None and (why := output_problem("--plot", args.plot, ".png")):
            raise ArgumentError(why)
        if not 10 <= args.grid <= 1000:
            raise ArgumentError(f"--grid: must be between 10 and 1000 (got {args.grid})")
        if not (args.clearance >= 0 and math.isfinite(args.clearance)):
            raise ArgumentError(f"--clearance: must be non-negative (got {args.clearance})")
        if args.refine is not None and not 0 <= args.refine <= MAX_REFINE:
            raise ArgumentError(f"--refine: must be between 0 and {MAX_REFINE} (got {args.refine})")
        if not 2 <= args.samples <= MAX_SAMPLES:
            raise ArgumentError(
                f"--samples: must be between 2 and {MAX_SAMPLES} (got {args.samples})"
            )
        model, skill, report = load_checkpoint(args.model)
        try:
            tolerance = ManifoldTolerance.of(report, model)
        except ValueError as exc:
            raise CheckpointError(f"{args.model}: {exc}") from None
        P, Q = model.position_dim, model.orientation_dim
        start = _pose("--start", args.start, P, Q)
        goal = _pose("--goal", args.goal, P, Q)
        via = [_pose("--via", v, P, Q) for v in args.via]
        spheres, eta = _spheres(args.obstacle, P)
        vae = _on_manifold(model, tolerance, [("--start", start), ("--goal", goal),
                                   *(("--via", v) for v in via)])  # fmt: skip
    except (ArgumentError, CheckpointError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from planner.geodesic import GeodesicPlanner, PlanningError
    from planner.latent_graph import LatentGraph

    refine = {} if args.refine is None else {"refine_iterations": args.refine}
    planner = GeodesicPlanner(vae, LatentGraph(vae, size=args.grid), samples=args.samples,
                              off_manifold=tolerance.warn,
                              mirror=LatentGraph(vae, size=args.grid, half=-1),
                              **refine)  # fmt: skip
    planner.set_obstacles(spheres, eta, hard=args.hard, clearance=args.clearance)
    try:
        geo = planner.plan(start, goal, via)
    except PlanningError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for w in geo.warnings:
        print(f"{prog}: warning: {w}", file=sys.stderr)
    msg = (f"wrote {args.out}: {len(geo.position)} poses, TCP path {geo.arc_length[-1]:.3f} m, "
           f"Riemannian length {geo.length:.3f}")  # fmt: skip
    try:
        if args.plot is not None:  # the figure first: a failed figure leaves no path file
            _plot(args.plot, model, skill.name, geo.latent, spheres, eta)
            msg += f"; figure {args.plot}"
        _write_path(args.out, geo)
    except OSError as exc:
        print(f"{prog}: error: cannot write the output ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(msg)
    return 0


def _on_manifold(model, tolerance, poses: list[tuple[str, np.ndarray]]):
    """The model's NumpyVAE, once no pose is far off its learned manifold (ArgumentError)."""
    from app.pose_checks import manifold_problem
    from planner.numpy_vae import NumpyVAE

    vae = NumpyVAE(model)
    for arg, pose in poses:
        if (why := manifold_problem(vae, tolerance, pose)) is not None:
            raise ArgumentError(f"{arg}: {why}")
    return vae


def _spheres(texts: list[str], P: int):
    """(Spheres, eta (K,)) of the --obstacle arguments, each `c1,...,cP,radius,eta`."""
    from geometry.spheres import Spheres
    from planner.ambient import check_spheres

    rows = [_numbers("--obstacle", text, P + 2) for text in texts]
    v = np.array(rows, dtype=float).reshape(-1, P + 2)
    spheres, eta = Spheres.at_rest(v[:, :P].reshape(-1, P), v[:, P]), v[:, P + 1].copy()
    for k, text in enumerate(texts):
        try:
            check_spheres(spheres.take([k]), eta[k : k + 1], P)
        except ValueError as exc:
            raise ArgumentError(f"--obstacle: {text!r}: {exc}") from None
    return spheres, eta


def _write_path(out: Path, geo) -> None:
    from model.atomic_file import atomic_target

    with atomic_target(out, suffix=".npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, position=geo.position, orientation=geo.orientation, latent=geo.latent,
                 length=np.float64(geo.length), arc_length=geo.arc_length,
                 graph_length=np.float64(geo.graph_length))  # fmt: skip


def _plot(out: Path, model, skill_name: str, latent: np.ndarray, spheres, eta) -> None:
    from model.dataset import load_dataset
    from model.plots import plot_geodesic

    ds = load_dataset(PRETRAINED_DIR / f"{skill_name}.npz")
    plot_geodesic(model, ds, latent, out, spheres, eta, title=f"{skill_name}: geodesic")
