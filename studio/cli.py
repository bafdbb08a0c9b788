"""The `studio` command line: one subcommand per job (``studio --help`` lists them)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from studio import __version__
from studio.exceptions import StudioError
from studio.serve import add_replay_arguments, add_serve_arguments

_Handler = Callable[[argparse.Namespace], int]


def _robots(args: argparse.Namespace) -> int:
    """Print every robot with its arms, joints and limits."""
    import numpy as np

    from studio.sim.robot import ROBOTS, load_robot

    for name in ROBOTS:
        robot = load_robot(name)
        print(f"{name}: {robot.robot_file}")
        for side, arm in robot.arms.items():
            limits = ", ".join(
                f"{j} [{np.degrees(lo):.0f}, {np.degrees(hi):.0f}] deg"
                for j, lo, hi in zip(arm.joint_names, arm.lower, arm.upper, strict=True)
            )
            print(f"  {side} arm: {limits}")
    return 0


def _teach(args: argparse.Namespace) -> int:
    """Record demonstrations of a task with the scripted teacher."""
    from studio.tasks.teacher import teach_box

    paths = teach_box(robot=args.robot, arm=args.arm, count=args.demos, seed=args.seed, out=Path(args.out))
    print(f"recorded {len(paths)} demonstrations of the {args.task} task into {args.out}")
    return 0


def _experiment(args: argparse.Namespace) -> int:
    """Rerun thesis experiments; write CSV, PNG and markdown (report.md for `all`)."""
    from studio.lab.experiments import main_experiment

    return main_experiment(args)


def _add_experiment(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("experiment", help="rerun a thesis experiment: tables, plots and a report section")
    p.add_argument("name", help="experiment name (reaching-dot, stirring, cost-maps, ...) or all")
    p.add_argument("--quick", action="store_true", help="reduced version (coarse grids, few demonstrations)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default min(2, CPUs))")
    p.add_argument("--out", default="lab-report", help="output folder (default ./lab-report)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address; run the sweep on that cluster")
    p.add_argument("--seed", type=int, default=1, help="experiment seed (default 1)")
    p.set_defaults(handler=_experiment)


def _bench_lasa(args: argparse.Namespace) -> int:
    """Run the LASA handwriting benchmark."""
    from studio.lab.lasa_bench import main_lasa

    return main_lasa(args)


def _add_bench(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run a benchmark (LASA handwriting, beside SEDS's published figures)")
    bench = p.add_subparsers(dest="bench", required=True, metavar="BENCH")
    q = bench.add_parser("lasa", help="LASA handwriting benchmark (ds-opt protocol) beside SEDS's figures")
    q.add_argument(
        "--data", required=True, help="folder of the LASA .mat files (read in place, never copied)"
    )
    q.add_argument("--out", default="out/lasa", help="output folder for CSV + markdown (default out/lasa)")
    q.add_argument("--shapes", default=None, help="comma-separated shapes, e.g. Sshape,Angle (default: all)")
    q.add_argument(
        "--methods", default=None, help="comma-separated of gmr_vite,learned_ds,gmr_ds (default: all)"
    )
    q.add_argument("--workers", type=int, default=1, help="processes, one shape each (default 1)")
    q.add_argument("--seed", type=int, default=0, help="seed of every EM initialisation (default 0)")
    q.set_defaults(handler=_bench_lasa)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="studio",
        description=(
            "RbD Studio: teach a simulated humanoid arm by demonstration, reproduce the task in new "
            "situations, and let it relearn by trial and error (Guenter, EPFL thesis 2009)."
        ),
    )
    parser.add_argument("--version", action="version", version=f"studio {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    add_serve_arguments(
        sub.add_parser(
            "serve",
            help="start the studio: the landing page, the 3-D studio and the HTTP API",
            description="Start the studio on 127.0.0.1 (sessions stored under ./sessions by default).",
        )
    )
    add_replay_arguments(sub.add_parser("replay", help="open a session's Rerun recording"))

    p = sub.add_parser("robots", help="list the robots, their arms, joints and limits")
    p.set_defaults(handler=_robots)

    p = sub.add_parser(
        "teach",
        help="record demonstrations with the scripted teacher",
        description="Drive the simulated arm through a task like a person's hand would, and save each "
        "demonstration (.npz + .json) as the robot's encoders would have recorded it.",
    )
    p.add_argument("task", choices=["box"], help="the task to demonstrate")
    p.add_argument("--demos", type=int, default=26, help="number of demonstrations (default 26)")
    p.add_argument("--seed", type=int, default=1, help="seed of the teacher's variations (default 1)")
    p.add_argument("--robot", default="hoap3", help="robot that is taught (default hoap3)")
    p.add_argument("--arm", default="right", choices=["left", "right"], help="arm that is taught")
    p.add_argument("--out", default="demos", help="output folder (default ./demos)")
    p.set_defaults(handler=_teach)

    _add_experiment(sub)
    _add_bench(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `studio` command; returns the process exit status."""
    args = _parser().parse_args(argv)
    handler: _Handler = args.handler
    try:
        return handler(args)
    except StudioError as error:
        print(f"studio: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
