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

    from studio.robot import ROBOTS, load_robot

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
    from studio.teacher import teach_box

    paths = teach_box(robot=args.robot, arm=args.arm, count=args.demos, seed=args.seed, out=Path(args.out))
    print(f"recorded {len(paths)} demonstrations of the {args.task} task into {args.out}")
    return 0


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
