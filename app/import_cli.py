"""`geoskill import`: recorded demonstrations into the dataset format (model.dataset).

    geoskill import DEMOS.csv [MORE.csv ...] --out DATA.npz [--unit m|cm|mm]
                    [--quaternion-order wxyz|xyzw]
    geoskill import DEMO.bag [MORE.bag ...] --out DATA.npz [--unit m|cm|mm]
                    [--topic /pose | --frame TCP [--parent BASE]]

A CSV file holds any number of demonstrations (model.csv_demos: the columns and their names); a
bag (a ROS 1 `.bag` file or a ROS 2 bag folder) holds one (model.bag_demos: PoseStamped or TF).
Several files are joined, one after the other. Positions are converted from `--unit` to metres.
Bad input gets one line naming the file (and the line and column) or the argument and the
reason, exit code 2, and no output file.
"""

from __future__ import annotations

import sys
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, output_problem
from model.csv_demos import QUATERNION_ORDERS
from model.dataset import UNITS

PROG = "geoskill import"


def import_parser() -> OneLineParser:
    p = OneLineParser(prog=PROG, description="Turn recorded demonstrations (CSV, ROS bags) into "
                      "a dataset .npz.")  # fmt: skip
    p.add_argument("files", nargs="+", type=Path, metavar="FILE",
                   help="CSV files, or ROS 1 .bag files / ROS 2 bag folders (one demo each)")
    p.add_argument("--out", type=Path, required=True, help="dataset to write (.npz)")
    p.add_argument("--unit", default="m", choices=list(UNITS),
                   help="unit of the positions in the files (default m)")
    p.add_argument("--quaternion-order", default="wxyz", choices=list(QUATERNION_ORDERS),
                   help="CSV: the order of the columns q0..q3 (default wxyz)")
    p.add_argument("--topic", default=None,
                   help="bags: the PoseStamped topic (default: the bag's only one)")
    p.add_argument("--frame", default=None, help="bags: read this TF frame instead of a topic")
    p.add_argument("--parent", default=None, help="bags: the TF frame's parent frame")
    return p


def _kind(path: Path) -> str:
    return "csv" if path.suffix.lower() == ".csv" else "bag"


def import_main(argv: list[str] | None = None) -> int:
    """Run `geoskill import`; returns the exit code."""
    try:
        args = import_parser().parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one line
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    from model.dataset import DatasetError, save_dataset

    def fail(msg: str) -> int:
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT

    if why := output_problem("--out", args.out, ".npz"):
        return fail(why)
    kinds = {_kind(f) for f in args.files}
    if len(kinds) > 1:
        return fail("FILE: give CSV files or bags, not both")
    csv_files = kinds == {"csv"}
    if csv_files and (args.topic or args.frame or args.parent):
        return fail("--topic/--frame/--parent: for bags, not CSV files")
    if not csv_files and args.quaternion_order != "wxyz":
        return fail("--quaternion-order: for CSV files (a bag's messages name their parts)")
    if args.topic is not None and args.frame is not None:
        return fail("--topic and --frame: give one (a PoseStamped topic or a TF frame)")
    if args.parent is not None and args.frame is None:
        return fail("--parent: needs --frame")
    try:
        ds = _read(args, csv_files)
        save_dataset(args.out, ds)
    except DatasetError as exc:
        return fail(str(exc))
    except OSError as exc:
        return fail(f"--out: {args.out}: cannot write ({exc.strerror or exc})")
    P, Q = ds.position.shape[1], ds.orientation.shape[1]
    print(f"{ds.n_demos} demos, {len(ds.demo)} poses (positions {P}-D in m, orientations on "
          f"S^{Q - 1}) -> {args.out}")  # fmt: skip
    return 0


def _read(args, csv_files: bool):
    """The dataset of all the files, joined (demos numbered on across files)."""
    from model.bag_demos import read_bag_demos
    from model.csv_demos import read_csv_demos

    if csv_files:
        return read_csv_demos(list(args.files), args.unit, args.quaternion_order)
    return read_bag_demos(args.files, args.unit, args.topic, args.frame, args.parent)
