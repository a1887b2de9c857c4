"""`geoskill train` and `geoskill plot`: learn a skill's manifold, draw its latent space.

    geoskill train (--skill NAME | --data FILE.npz) --out MODEL.pt [--epochs N] [--seed N]
    geoskill train ... --seeds 0-4 [--folds K] [--candidates DIR] [--workers 2] [--ray ADDRESS]
    geoskill plot --model MODEL.pt --out FIG.png [--data FILE.npz]

Bad input gets one line naming the argument or file and the reason, exit code 2, and no output.
"""

from __future__ import annotations

import sys
from importlib.resources import files
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, output_problem

PRETRAINED_DIR = Path(str(files("model"))) / "pretrained"  # the shipped skills (package data)


def _fail(prog: str, msg: str) -> int:
    print(f"{prog}: error: {msg}", file=sys.stderr)
    return EXIT_BAD_INPUT


def train_main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="geoskill train", description="Train the VAE of a skill (two phases).")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--skill", help="skill name or YAML; its shipped dataset is used")
    src.add_argument("--data", type=Path, help="dataset .npz to train on instead")
    p.add_argument(
        "--skill-config", default=None, help="skill config for --data (default: by P and Q)"
    )
    p.add_argument("--out", type=Path, required=True, help="checkpoint to write (.pt)")
    p.add_argument("--epochs", type=int, default=None, help="phase-1 epochs (default: config)")
    seeding = p.add_mutually_exclusive_group()
    seeding.add_argument("--seed", type=int, default=None, help="default: the config's seed")
    seeding.add_argument("--seeds", default=None, metavar="0-4",
                         help="train these seeds and keep the one that does best on held-out "
                              "demos (app/seed_selection.py)")  # fmt: skip
    p.add_argument("--folds", type=int, default=None,
                   help="with --seeds: held-out folds (default: leave one demo out)")
    p.add_argument("--candidates", type=Path, default=None, metavar="DIR",
                   help="with --seeds: also write every seed's model, DIR/<skill>_seed<N>.pt")
    p.add_argument("--workers", type=int, default=2, help="with --seeds: trainings at a time")
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="with --seeds: train on this Ray cluster (auto: the one this machine "
                        "is in)")  # fmt: skip
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    from model.config_io import ConfigError
    from model.dataset import DatasetError, load_dataset
    from model.skill_config import load_skill

    prog = "geoskill train"
    if args.epochs is not None and args.epochs < 1:
        return _fail(prog, f"--epochs: must be at least 1 (got {args.epochs})")
    if args.seed is not None and args.seed < 0:
        return _fail(prog, f"--seed: must be a non-negative integer (got {args.seed})")
    seeds = None
    if args.seeds is not None:
        from app.seed_selection import parse_seeds

        try:
            seeds = parse_seeds(args.seeds)
        except ValueError as exc:
            return _fail(prog, f"--seeds: {exc}")
    elif args.folds is not None or args.ray is not None or args.candidates is not None:
        return _fail(prog, "--folds, --candidates and --ray go with --seeds")
    if args.candidates is not None and args.candidates.exists() and (
            not args.candidates.is_dir() or any(args.candidates.iterdir())):  # fmt: skip
        return _fail(prog, f"--candidates: {args.candidates} is not an empty folder")
    if args.workers < 1:
        return _fail(prog, f"--workers: must be at least 1 (got {args.workers})")
    if why := output_problem("--out", args.out, ".pt"):
        return _fail(prog, why)
    try:
        if args.skill is not None:
            skill = load_skill(args.skill)
            data_path = PRETRAINED_DIR / f"{skill.name}.npz"
        else:
            data_path = args.data
            skill = load_skill(args.skill_config or _default_skill(args.data))
        ds = load_dataset(data_path)
    except (ConfigError, DatasetError) as exc:
        return _fail(prog, str(exc))
    from model.checkpoint import save_checkpoint
    from model.training import format_report, train

    every: dict = {}  # with --seeds: each seed's model and report
    try:
        if seeds is None:
            model, report = train(ds, skill, args.epochs, args.seed, progress=not args.quiet)
        else:
            from app.seed_selection import demo_folds, format_selection, select

            try:
                folds = demo_folds(ds.n_demos, args.folds)
            except ValueError as exc:
                return _fail(prog, f"--folds: {exc}")
            model, report, every = select(ds, skill, seeds, folds, args.epochs, args.workers,
                                          args.ray, progress=not args.quiet)  # fmt: skip
            print(format_selection(report["selection"]))
    except FloatingPointError as exc:  # a numerical fault, not bad input: no checkpoint
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 1
    except ValueError as exc:
        return _fail(prog, f"{data_path}: {exc}")
    try:
        save_checkpoint(args.out, model, skill, report)
    except OSError as exc:
        return _fail(prog, f"--out: {args.out}: cannot write ({exc})")
    if args.candidates is not None:
        try:
            args.candidates.mkdir(parents=True, exist_ok=True)
            for seed, (m, r) in sorted(every.items()):
                save_checkpoint(args.candidates / f"{skill.name}_seed{seed}.pt", m, skill, r)
        except OSError as exc:
            return _fail(prog, f"--candidates: {args.candidates}: cannot write ({exc})")
    print(format_report(report))
    return 0


def _default_skill(data: Path) -> str:
    """The shipped skill whose dimensions match a dataset's (toy for P=2, else grasp)."""
    import numpy as np

    try:
        with np.load(data) as f:
            return "toy_jc" if f["position"].shape[1] == 2 else "grasp"
    except Exception:  # unreadable: load_dataset reports it properly
        return "grasp"


def plot_main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="geoskill plot", description="Draw paper Fig. 5 for a trained model.")
    p.add_argument("--model", type=Path, required=True, help="checkpoint (.pt)")
    p.add_argument("--out", type=Path, required=True, help="figure to write (.png)")
    p.add_argument("--data", type=Path, default=None, help="dataset (default: the skill's)")
    args = p.parse_args(argv)
    from model.checkpoint import CheckpointError, load_checkpoint
    from model.dataset import DatasetError, load_dataset
    from model.plots import plot_latent

    prog = "geoskill plot"
    if why := output_problem("--out", args.out, ".png"):
        return _fail(prog, why)
    try:
        model, skill, _ = load_checkpoint(args.model)
        ds = load_dataset(args.data or PRETRAINED_DIR / f"{skill.name}.npz")
    except (CheckpointError, DatasetError) as exc:
        return _fail(prog, str(exc))
    dims = (ds.position.shape[1], ds.orientation.shape[1])
    if dims != (model.position_dim, model.orientation_dim):
        return _fail(
            prog,
            f"--data: {args.data}: P={dims[0]}, Q={dims[1]} but the model is for "
            f"P={model.position_dim}, Q={model.orientation_dim}",
        )
    try:
        plot_latent(model, ds, args.out, title=f"{skill.name}: variance and magnification factor")
    except OSError as exc:
        return _fail(prog, f"--out: {args.out}: cannot write ({exc})")
    print(f"wrote {args.out}")
    return 0
