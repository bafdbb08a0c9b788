"""The `studio` command line: one subcommand per job (``studio --help`` lists them)."""

from __future__ import annotations

import argparse
import errno
import logging
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from studio import __version__
from studio.exceptions import StudioError
from studio.serve import add_replay_arguments, add_serve_arguments

_Handler = Callable[[argparse.Namespace], int]
LOG_LEVELS = ("debug", "info", "warning", "error", "critical")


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
    """Record demonstrations of a task with its scripted teacher; write ``<task>_<i>.npz`` + ``.json``."""
    from studio.demos.files import save_demonstration
    from studio.tasks import get_task

    task = get_task(args.task)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    demos = task.demonstrate(args.robot, args.arm, args.demos, args.seed)
    for i, demo in enumerate(demos):
        save_demonstration(demo, out / f"{task.name}_{i:03d}")
    print(f"recorded {len(demos)} demonstrations of the {task.name} task into {out}")
    return 0


def _import_demos(args: argparse.Namespace) -> int:
    """Add a ``studio teach`` folder's demonstrations to a stored session (the server must not be running)."""
    from studio.demos.folder import load_demonstration_folder
    from studio.session.manager import SessionManager, default_root, folder_lock

    root = args.sessions if args.sessions is not None else default_root()
    demos, lock = load_demonstration_folder(args.folder), folder_lock(root)
    manager = SessionManager(root)
    try:
        added = [manager.get(args.session).import_demonstration(d)["index"] for d in demos]
    finally:
        manager.close()
        lock.release()
    print(f"imported {len(added)} demonstrations into session {args.session} as {added}")
    return 0


class _Overall:
    """The overall k/N of a long command on stderr: a tqdm bar on a terminal, else one line per step (a log).

    ``show(done, total, info)`` after each step; also a context manager that closes the bar.
    """

    def __init__(self, label: str, unit: str) -> None:
        from tqdm import tqdm

        self._bar = tqdm(desc=label, total=None, unit=f" {unit}", dynamic_ncols=True, disable=None)

    def show(self, done: int, total: int, info: str) -> None:
        if self._bar.disable:
            print(f"[{done}/{total}] {info}", file=sys.stderr, flush=True)
            return
        self._bar.total = total
        self._bar.set_postfix_str(info, refresh=False)
        self._bar.update(done - self._bar.n)

    def write(self, line: str) -> None:
        """Print ``line`` above the bar."""
        self._bar.write(line, file=sys.stdout)

    def __enter__(self) -> _Overall:
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.close()


class _LazyHelp(argparse.Action):
    """``-h/--help`` whose epilog is built when asked for, so that ``studio --help`` imports nothing heavy."""

    def __init__(self, option_strings: Sequence[str], dest: str, epilog: Callable[[], str], **kw) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help="show this help")
        self._epilog = epilog

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        parser.epilog = self._epilog()
        parser.print_help()
        parser.exit()


def _tasks_help() -> str:
    from studio.tasks import TASKS

    lines = [f"  {name:<10} {re.split('[:;,.]', task.description)[0]}" for name, task in TASKS.items()]
    return "tasks:\n" + "\n".join(lines)


def _experiments_help() -> str:
    from studio.lab.experiments import EXPERIMENTS

    lines = [f"  {name:<16} {e.title}" for name, e in EXPERIMENTS.items()]
    return "experiments:\n" + "\n".join(lines) + "\n  all              every experiment, and report.md"


def _experiment(args: argparse.Namespace) -> int:
    """Rerun thesis experiments; write CSV, PNG and markdown (report.md for `all`, with an overall bar)."""
    from studio.lab.experiments import EXPERIMENTS, main_experiment, run_experiments
    from studio.lab.report import write_report
    from studio.lab.settings import differences

    if args.name != "all":
        return main_experiment(args)
    out, sections = Path(args.out), []
    with _Overall("experiments", "experiment") as bar:
        for k, name in enumerate(EXPERIMENTS):
            bar.show(k, len(EXPERIMENTS), f"running {name}")
            options = {"quick": args.quick, "workers": args.workers, "scheduler": args.scheduler}
            (section,) = run_experiments([name], out, **options, seed=args.seed)
            sections.append(section)
            judged = [c.agrees for c in section.comparisons if c.agrees is not None]
            bar.write(f"{name}: {sum(judged)}/{len(judged)} agree with the thesis, {section.wall_s:.1f} s")
            bar.show(k + 1, len(EXPERIMENTS), f"{name} done")
    print(f"wrote {write_report(out, sections, settings=differences())}", file=sys.stderr)
    return 0


def _add_experiment(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="rerun a thesis experiment: tables, plots and a report section",
        add_help=False,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-h", "--help", action=_LazyHelp, epilog=_experiments_help)
    p.add_argument("name", help="an experiment listed below, or all")
    p.add_argument("--quick", action="store_true", help="reduced version (coarse grids, few demonstrations)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default min(2, CPUs))")
    p.add_argument("--out", default="lab-report", help="output folder (default ./lab-report)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address; run the sweep on that cluster")
    p.add_argument("--seed", type=int, default=1, help="experiment seed (default 1)")
    p.set_defaults(handler=_experiment)


def _bench_lasa(args: argparse.Namespace) -> int:
    """Run the LASA handwriting benchmark, with a bar of the shapes done."""
    from studio.lab.lasa_bench import main_lasa

    with _Overall("LASA", "shape") as bar:
        return main_lasa(args, lambda done, total, info: bar.show(done, total, info["shape"]))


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
    parser.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        default="warning",
        help="what the studio and its server log to stderr (default warning)",
    )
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
        add_help=False,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-h", "--help", action=_LazyHelp, epilog=_tasks_help)
    p.add_argument("task", help="the task to demonstrate (listed below)")
    p.add_argument("--demos", type=int, default=26, help="number of demonstrations (default 26)")
    p.add_argument("--seed", type=int, default=1, help="seed of the teacher's variations (default 1)")
    p.add_argument("--robot", default="hoap3", help="robot that is taught (default hoap3)")
    p.add_argument("--arm", default="right", choices=["left", "right"], help="arm that is taught")
    p.add_argument("--out", default="demos", help="output folder (default ./demos)")
    p.set_defaults(handler=_teach)

    p = sub.add_parser("import-demos", help="add a `studio teach` folder's demonstrations to a session")
    p.add_argument("folder", help="the folder of .npz + .json demonstrations")
    p.add_argument("--session", required=True, help="id of the session that receives them")
    p.add_argument("--sessions", type=Path, default=None, help="sessions directory")
    p.set_defaults(handler=_import_demos)

    _add_experiment(sub)
    _add_bench(sub)
    return parser


EXIT_INPUT, EXIT_INTERRUPTED, EXIT_CLOSED_PIPE = 2, 130, 141
"""Exit statuses besides 0 and a subcommand's own: a bad argument or input (and a port in use), Ctrl-C,
and a reader that closed the pipe (``studio robots | head``), as a shell reports SIGINT and SIGPIPE."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the `studio` command; returns the process exit status (see :data:`EXIT_INPUT`)."""
    args = _parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    handler: _Handler = args.handler
    try:
        return handler(args)
    except StudioError as error:
        print(f"studio: error: {error}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:
        # The reader went away: nothing more to say, and no second error when Python flushes stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_CLOSED_PIPE
    except KeyboardInterrupt:
        print("studio: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as error:
        if error.errno not in (errno.EADDRINUSE, errno.EACCES) or getattr(args, "port", None) is None:
            raise
        reason = "is in use (another studio?)" if error.errno == errno.EADDRINUSE else "needs more rights"
        print(f"studio: error: port {args.port} {reason}; choose another with --port", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
