"""The registry of the lab's experiments and the ``studio experiment`` command.

An experiment is a name, a title and ``run(out, quick, workers, scheduler, seed) -> Section``; it writes
its CSV tables and PNG plots under ``out / name`` and returns its part of the report. Registering one is
one line::

    register("stirring", "Stirring the fondue at locations A-D (fig. 3.9)", exp_stirring.run_stirring)
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from studio.exceptions import InvalidInput
from studio.lab import (
    exp_ch3,
    exp_ch5,
    exp_ch45,
    exp_chess,
    exp_embodiment,
    exp_learned_ds,
    exp_methods,
    exp_stirring,
)
from studio.lab.report import Section, write_report, write_section
from studio.lab.settings import differences
from studio.lab.sweep import default_workers, outside_cpu_s

Runner = Callable[[Path, bool, int, "str | None", int], Section]


@dataclass(frozen=True)
class Experiment:
    """A named experiment: ``run(out, quick, workers, scheduler, seed) -> Section``."""

    name: str
    title: str
    run: Runner


EXPERIMENTS: dict[str, Experiment] = {}
"""Every registered experiment by name, in registration order (the order of the report)."""


def register(name: str, title: str, run: Runner) -> Experiment:
    """Add an experiment to :data:`EXPERIMENTS`; a name can be registered once (InvalidInput otherwise)."""
    if name in EXPERIMENTS or name == "all":
        raise InvalidInput(f"experiment name {name!r} is taken (or reserved)", field="name")
    EXPERIMENTS[name] = Experiment(name, title, run)
    return EXPERIMENTS[name]


register(
    "reaching-dot",
    "Contralateral reaching with and without the dot (figs. 3.7-3.8)",
    exp_ch3.run_reaching_dot,
)
register("stirring", "Stirring the fondue at locations A-D (fig. 3.9)", exp_stirring.run_stirring)
register("cost-maps", "Cost maps for chess, bucket and sugar (figs. 3.17, 3.20, 3.23)", exp_ch3.run_cost_maps)
register(
    "nac-starts",
    "eNAC over 23 starts on a vertical line (figs. 4.11, 4.14, 4.17, 4.20)",
    exp_ch45.run_nac_starts,
)
register("methods-60", "NAC vs Taguchi vs CMA-ES over 60 starts (figs. 4.23-4.25)", exp_methods.run_methods)
register(
    "potential-field", "Potential field with and without the repulsor (fig. 5.4)", exp_ch5.run_potential_field
)
register(
    "learned-repulsor", "Learning the repulsor for three starts (figs. 5.7-5.9)", exp_ch5.run_learned_repulsor
)
register(
    "learned-ds",
    "The learned DS and its Taguchi optimisation (figs. 5.10-5.11)",
    exp_learned_ds.run_learned_ds,
)
register("chess", "The chess task over 23 starts (fig. A.2)", exp_chess.run_chess)
register(
    "embodiment",
    "Teach on Robota II, reproduce on HOAP-3 and HOAP-2 (cross-embodiment)",
    exp_embodiment.run_embodiment,
)


def run_experiments(
    names: list[str],
    out: Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    seed: int = 1,
) -> list[Section]:
    """Run the named experiments (or every one for ``["all"]``) and return their sections."""
    chosen = list(EXPERIMENTS) if names == ["all"] else names
    unknown = [n for n in chosen if n not in EXPERIMENTS]
    if unknown:
        raise InvalidInput(
            f"experiment must be one of {['all', *EXPERIMENTS]}, got {unknown}", field="experiment"
        )
    workers = default_workers() if workers is None else workers
    sections = []
    for n in chosen:
        cpu = _cpu_s()
        section = EXPERIMENTS[n].run(Path(out), quick, workers, scheduler, seed)
        sections.append(replace(section, title=EXPERIMENTS[n].title, cpu_s=_cpu_s() - cpu))
    return sections


def _cpu_s() -> float:
    """CPU seconds of this process, its finished children and its jobs run elsewhere or taken from a cache."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system + outside_cpu_s()


def main_experiment(args: argparse.Namespace) -> int:
    """``studio experiment NAME [--quick] [--workers N] [--out DIR] [--scheduler ADDRESS] [--seed S]``.

    NAME ``all`` writes the whole report to ``DIR/report.md``; one experiment writes ``DIR/NAME.md``.
    """
    out = Path(args.out)
    sections = run_experiments(
        [args.name], out, quick=args.quick, workers=args.workers, scheduler=args.scheduler, seed=args.seed
    )
    for s in sections:
        judged = [c.agrees for c in s.comparisons if c.agrees is not None]
        print(f"{s.name}: {sum(judged)}/{len(judged)} agree, {s.wall_s:.1f} s wall, {s.cpu_s:.1f} s CPU")
    if args.name == "all":
        path = write_report(out, sections, settings=differences())
    else:
        path = write_section(out, sections[0])
    print(f"wrote {path}", file=sys.stderr)
    return 0
