"""Command-line entry points: `run-controller` and `geoskill` (the composition root)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from app.cli_parser import EXIT_BAD_INPUT, OneLineParser, output_problem
from model.config_io import ConfigError


def _run_controller_parser() -> argparse.ArgumentParser:
    from sim.scenario import DEFAULT_SCENARIO

    p = OneLineParser(prog="run-controller",
                      description="Run a scenario on a simulated arm, or on a Franka.")  # fmt: skip
    p.add_argument(
        "--scenario",
        default=DEFAULT_SCENARIO,
        help=f"scenario name or YAML file (default: {DEFAULT_SCENARIO})",
    )
    p.add_argument(
        "--out", type=Path, default=None, help="run folder (default: runs/<scenario>-<time>)"
    )
    p.add_argument("--seed", type=int, default=0, help="varies the obstacles' timing and paths")
    p.add_argument(
        "--robot",
        default=None,
        help="the robot: a file of configs/robots/ by name (panda, the default; fr3) or a robot "
        "YAML, simulated in MuJoCo; or franka: the FR3 at --host, through franky",
    )
    p.add_argument("--host", default=None,
                   help="with --robot franka: the robot's (or franky-sim's) address")  # fmt: skip
    p.add_argument("--yes", action="store_true",
                   help="with --robot franka: move the arm to its start without asking")
    p.add_argument(
        "--obstacles-from",
        default=None,
        metavar="HOST:PORT",
        help="with --realtime or --robot franka: take the obstacles from a perception feed, UDP "
        "datagrams to this address (robots/live_obstacles.py has the format), instead of the "
        "scenario's",
    )
    p.add_argument("--obstacle-slots", type=int, default=None,
                   help="with --obstacles-from: how many spheres it may name (ids 0..N-1; 4)")
    p.add_argument(
        "--no-realtime-kernel",
        action="store_true",
        help="with --robot franka: this kernel has no real-time capabilities (franky-sim, a "
        "desktop); libfranka is told to ignore them (never on a real robot's control PC)",
    )
    p.add_argument("--headless", action="store_true", help="no viewer (the default)")
    p.add_argument(
        "--viewer",
        action="store_true",
        help="show the run in MuJoCo's viewer, in real time (where a display "
        "exists; otherwise one line says so and the run goes on headless)",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="pace the loop to the wall clock; the planner in its own process",
    )
    p.add_argument("--pin", action="store_true",
                   help="with --realtime: the loop on CPU 0, the planner on CPU 1")  # fmt: skip
    p.add_argument("--from-group", type=int, default=None,
                   help="geodesic scenarios: start at the first demo of this group")  # fmt: skip
    p.add_argument("--to-group", type=int, default=None,
                   help="geodesic scenarios: end at the first demo of this group")  # fmt: skip
    p.add_argument(
        "--no-distance-constraints",
        action="store_true",
        help="switch off the link-obstacle rows of the safety QP (to show they matter)",
    )
    p.add_argument("--no-video", action="store_true", help="do not render video.mp4")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run_controller(argv: list[str] | None = None) -> int:
    args = _run_controller_parser().parse_args(argv)
    from app.run_checks import check_robot, check_scenario
    from app.run_scenario import run_scenario
    from controller.robot_config import load_robot_config
    from sim.scenario import load_scenario, resolve_scenario_path, with_groups

    try:
        if args.seed < 0:
            raise ConfigError(f"--seed: must be a non-negative integer (got {args.seed})")
        for flag, v in (("--from-group", args.from_group), ("--to-group", args.to_group)):
            if v is not None and v < 0:
                raise ConfigError(f"{flag}: must be a non-negative integer (got {v})")
        if args.out is not None and (why := output_problem("--out", args.out, folder=True)):
            raise ConfigError(why)
        scenario = with_groups(load_scenario(args.scenario), args.from_group, args.to_group)
        robot_file, on_franka = robot_file_of(args.robot)
        if on_franka and not args.host:
            raise ConfigError("--host: needed with --robot franka (the robot's address)")
        if args.host and not on_franka:
            raise ConfigError("--host: only with --robot franka")
        if args.obstacles_from is not None and not (on_franka or args.realtime):
            raise ConfigError("--obstacles-from: only with --realtime or --robot franka (a live "
                              "feed keeps the wall clock)")
        if args.obstacle_slots is not None and args.obstacles_from is None:
            raise ConfigError("--obstacle-slots: only with --obstacles-from")
        if args.obstacle_slots is not None and args.obstacle_slots < 1:
            raise ConfigError(f"--obstacle-slots: must be at least 1 (got {args.obstacle_slots})")
        for flag, given in (("--yes", args.yes), ("--no-realtime-kernel", args.no_realtime_kernel)):
            if given and not on_franka:
                raise ConfigError(f"{flag}: only with --robot franka")
        for flag, given in (("--realtime", args.realtime), ("--pin", args.pin),
                            ("--viewer", args.viewer)):  # fmt: skip
            if given and on_franka:
                raise ConfigError(f"{flag}: not with --robot franka (it keeps its own clock)")
        cfg = load_robot_config(robot_file)
        check_robot(cfg, str(robot_file))
        check_scenario(scenario, cfg, str(resolve_scenario_path(args.scenario)))
    except ConfigError as exc:
        print(f"run-controller: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or Path("runs") / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    viewer = args.viewer and not args.headless
    if viewer:
        from sim.live_viewer import display_missing

        if (why := display_missing()) is not None:
            print(f"run-controller: {why}", file=sys.stderr)
            viewer = False
    if on_franka:
        return _run_on_franka(args, scenario, cfg, out)
    perceived = None
    try:
        perceived = perception_feed(args)
        result = run_scenario(
            scenario,
            cfg,
            args.seed,
            not args.no_distance_constraints,
            progress=not args.quiet,
            source=str(resolve_scenario_path(args.scenario)),
            realtime=args.realtime or viewer,  # a viewer shows the motion at its own pace
            pin=args.pin,
            viewer=viewer,
            perceived=perceived,
        )
    except ConfigError as exc:  # e.g. a skill or a demo group that is not there
        print(f"run-controller: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:  # e.g. an unreachable start pose
        print(f"run-controller: error: {args.scenario}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        if perceived is not None:
            perceived.close()
    if (failed := _write_run(out, result, cfg, not args.no_video, robot_file)) is not None:
        return failed
    s = result.summary
    c = s["control"]
    print(
        json.dumps(
            {
                k: s[k]
                for k in (
                    "scenario",
                    "seed",
                    "success",
                    "collisions",
                    "table_contacts",
                    "min_clearance_m",
                    "goal_position_error_m",
                )
            }
        )
    )
    print(
        f"control step us p50 {c['step_us_p50']:.0f} p99 {c['step_us_p99']:.0f} "
        f"max {c['step_us_max']:.0f}; qp fallbacks {c['qp_fallbacks']}; wrote {out}"
    )
    return 0


def robot_file_of(arg: str | None) -> tuple[Path, bool]:
    """(the robot file, whether the run is on the Franka through franky) of --robot: None or a
    name of configs/robots/ (panda, fr3), `franka` (the FR3's file), or a YAML path."""
    from model.config_io import CONFIG_DIR

    robots = CONFIG_DIR / "robots"
    if arg is None:
        return robots / "panda.yaml", False
    if arg == "franka":
        return robots / "fr3.yaml", True
    if (robots / f"{arg}.yaml").is_file() and not arg.endswith((".yaml", ".yml")):
        return robots / f"{arg}.yaml", False
    return Path(arg), False


def perception_feed(args):
    """The LiveObstacles listening where --obstacles-from says (None without it); ConfigError
    for an address that is not HOST:PORT, ValueError for one it cannot listen on."""
    if args.obstacles_from is None:
        return None
    from robots.live_obstacles import LiveObstacles

    host, _, port = args.obstacles_from.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--obstacles-from: {args.obstacles_from!r} is not HOST:PORT (a port "
                          "from 1 to 65535)")  # fmt: skip
    try:
        return LiveObstacles(host, int(port), args.obstacle_slots or 4)
    except ValueError as exc:
        raise ConfigError(f"--obstacles-from: {exc}") from None


def _run_on_franka(args, scenario, cfg, out: Path) -> int:
    """run-controller --robot franka: the scenario on the FR3 at --host (app.franka_run)."""
    from app.franka_run import NotConfirmedError, run_franka
    from sim.scenario import resolve_scenario_path

    def ask(question: str) -> bool:
        if args.yes:
            return True
        try:
            return input(f"run-controller: {question} [y/N] ").strip().lower() in ("y", "yes")
        except (EOFError, KeyboardInterrupt):
            print(file=sys.stderr)
            return False

    live = None
    try:
        live = perception_feed(args)
        source = str(resolve_scenario_path(args.scenario))
        result = run_franka(scenario, cfg, args.host, args.seed, ask,
                            realtime_kernel=not args.no_realtime_kernel, source=source,
                            live=live)  # fmt: skip
    except NotConfirmedError as exc:
        print(f"run-controller: {exc} (--yes moves it without asking)", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ConfigError, ValueError) as exc:
        print(f"run-controller: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RuntimeError as exc:  # robots.franka.RobotError: unreachable, or lost at once
        print(f"run-controller: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # before the control loop (it handles its own): nothing to write
        print("run-controller: interrupted before the run began", file=sys.stderr)
        return 1
    finally:
        if live is not None:
            live.close()
    if (failed := _write_run(out, result, cfg, False, None)) is not None:
        return failed
    s = result.summary
    keys = ("scenario", "seed", "success", "stop_reason", "min_clearance_m",
            "goal_position_error_m")  # fmt: skip
    print(json.dumps({k: s[k] for k in keys}))
    c = s["control"]
    print(f"control step us p50 {c['step_us_p50']:.0f} p99 {c['step_us_p99']:.0f} "
          f"max {c['step_us_max']:.0f}; {c['cycles']} cycles; wrote {out}")  # fmt: skip
    if s["stop_reason"]:
        print(f"run-controller: the run stopped early: {s['stop_reason']}", file=sys.stderr)
        return 1
    return 0


def _write_run(out: Path, result, cfg, video: bool, robot: Path | None) -> int | None:
    """Write the run folder (summary, log, figures, the video if asked); None, or the exit code
    after a one-line error when it cannot be written."""
    from app.run_output import write_run

    try:
        write_run(out, result.summary, result.log,
                  lambda folder: _extras(folder, result, cfg, video, robot))  # fmt: skip
    except OSError as exc:
        print(f"run-controller: error: --out: {out}: cannot write ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT
    return None


def _extras(folder: Path, result, cfg, video: bool, robot: Path | None) -> None:
    """The run's figures and video (each written whole or not at all; a failure is one line)."""
    import numpy as np

    from app.run_figures import write_figures
    from sim.run_video import video_of_run

    try:
        write_figures(folder, result.summary, result.log, np.array(cfg.torque_limit))
    except Exception as exc:  # a figure is not worth losing the run for
        print(f"run-controller: warning: figures: {type(exc).__name__}: {exc}", file=sys.stderr)
    if not video:
        return
    why_not = video_of_run(folder / "log.npz", folder / "video.mp4", robot)
    if why_not:
        print(f"run-controller: {why_not}", file=sys.stderr)


def run_controller_main() -> None:
    sys.exit(run_controller())


COMMANDS = {
    "run": "run a scenario on the simulated Panda (same as run-controller)",
    "demos": "record a skill's demonstrations (geoskill demos --skill NAME --out FILE.npz)",
    "import": "turn recorded demos into a dataset (geoskill import DEMOS.csv|BAG --out FILE.npz)",
    "train": "train a skill's VAE (geoskill train --skill NAME --out MODEL.pt)",
    "plot": "draw the latent space of a model (geoskill plot --model MODEL.pt --out FIG.png)",
    "geodesic": "plan a geodesic between two poses (geoskill geodesic --model M.pt --start ...)",
    "capsules": "fit a robot's collision capsules (geoskill capsules --robot panda|fr3)",
    "campaign": "run random scenarios around a skill (geoskill campaign --skill NAME --runs N "
    "--out DIR)",
}


def _is_analytic_skill(argv: list[str]) -> bool:
    """True when `--skill` names a skill whose demos are generated analytically (the toy)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--skill")
    known, _ = p.parse_known_args(argv)
    if not known.skill:
        return False
    from model.skill_config import load_skill

    try:
        return load_skill(known.skill).demos.get("type") == "analytic_jc"
    except ConfigError:
        return False  # demos_main reports the bad skill file


def toy_demos(argv: list[str]) -> int:
    """`geoskill demos --skill toy_jc --out FILE.npz [--seed N]`: the analytic J/C dataset."""
    p = OneLineParser(prog="geoskill demos", description="Generate the analytic toy dataset.")
    p.add_argument("--skill", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--robot", type=Path, default=None, help="ignored (no robot in the toy)")
    args = p.parse_args(argv)
    from model.dataset import save_dataset
    from model.skill_config import load_skill, skill_path
    from model.toy_data import toy_jc_dataset
    from sim.demo_config import toy_demo_spec

    try:
        if args.seed < 0:
            raise ConfigError(f"--seed: must be a non-negative integer (got {args.seed})")
        if why := output_problem("--out", args.out, ".npz"):
            raise ConfigError(why)
        spec = toy_demo_spec(load_skill(args.skill), str(skill_path(args.skill)))
        ds = toy_jc_dataset(args.seed, spec.count, spec.points)
    except ConfigError as exc:
        print(f"geoskill demos: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        save_dataset(args.out, ds)
    except OSError as exc:
        print(f"geoskill demos: error: --out: {args.out}: cannot write ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{args.skill}: {ds.n_demos} demos, {len(ds.demo)} rows -> {args.out}")
    return 0


def geoskill(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        lines = "\n".join(f"  {k:8s} {v}" for k, v in COMMANDS.items())
        print(f"usage: geoskill COMMAND [options]\ncommands:\n{lines}")
        return 0
    if not argv or argv[0] not in COMMANDS:
        what = f"unknown command {argv[0]!r}" if argv else "a command is needed"
        print(f"geoskill: error: {what} (one of {', '.join(COMMANDS)}; geoskill --help says more)",
              file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    command, rest = argv[0], argv[1:]
    if command == "run":
        return run_controller(rest)
    if command == "demos":
        if _is_analytic_skill(rest):
            return toy_demos(rest)
        from app.demos_cli import demos_main

        return demos_main(rest)
    if command == "import":
        from app.import_cli import import_main

        return import_main(rest)
    if command == "campaign":
        from app.campaign_cli import campaign_main

        return campaign_main(rest)
    if command == "capsules":
        from app.capsules_cli import capsules_main

        return capsules_main(rest)
    if command == "geodesic":
        from app.geodesic_cli import geodesic_main

        return geodesic_main(rest)
    from app.model_cli import plot_main, train_main

    return train_main(rest) if command == "train" else plot_main(rest)


def geoskill_main() -> None:
    sys.exit(geoskill())
