"""Writing an experiment's results: CSV tables, PNG plots and a markdown section, thesis beside ours.

Figures use matplotlib's object interface (``matplotlib.figure.Figure`` drawn by the Agg canvas), so nothing
depends on a display or on pyplot's global state. :func:`write_report` assembles the sections into report.md.
"""

from __future__ import annotations

import csv
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def _verdict(agrees: bool | None) -> str:
    return "n/a" if agrees is None else "yes" if agrees else "no"


@dataclass(frozen=True)
class Comparison:
    """One row of a section's table: a quantity, the thesis's value and ours, and whether they agree.

    ``agrees`` is None where no verdict is possible: the thesis did not run it, or the quantity is on another
    scale (our reward units differ from the thesis's); such rows are shown as "n/a" and not counted.
    ``here`` is the value with the thesis's settings on our system (:mod:`studio.lab.settings`), ``ours``
    then the value with our settings; ``why`` names the setting that explains a remaining difference.
    """

    quantity: str
    thesis: str
    ours: str
    agrees: bool | None
    here: str | None = None
    why: str = ""


@dataclass(frozen=True)
class Section:
    """An experiment's part of the report.

    Attributes
    ----------
    name, title : registry name and heading
    summary : markdown paragraph: what was run, on what, and how the demonstrations were made
    comparisons : the thesis-vs-ours rows
    verdict : one sentence on agreement or difference (and why)
    tables, figures : files written (CSV, PNG)
    wall_s : wall time of the experiment [s]
    cpu_s : CPU time of the experiment [s], its pool's workers and the cached runs it reused included
    seed : the experiment's seed; each job's own seed is in its CSV rows
    quick : whether the reduced version ran
    """

    name: str
    title: str
    summary: str
    comparisons: Sequence[Comparison]
    verdict: str
    tables: Sequence[Path] = field(default_factory=tuple)
    figures: Sequence[Path] = field(default_factory=tuple)
    wall_s: float = 0.0
    seed: int = 0
    quick: bool = False
    cpu_s: float = 0.0

    @property
    def agrees(self) -> bool:
        """Whether every comparison with a verdict agrees with the thesis."""
        return all(c.agrees is not False for c in self.comparisons)

    def markdown(self, relative_to: Path) -> str:
        """The section as markdown, with links relative to ``relative_to`` (the report's folder)."""
        lines = [f"## {self.title}", "", self.summary, "", comparison_table(self.comparisons), ""]
        lines += [f"**Agreement.** {self.verdict}", ""]
        for figure in self.figures:
            lines.append(f"![{figure.stem}]({_relative(figure, relative_to)})")
        if self.figures:
            lines.append("")
        if self.tables:
            links = ", ".join(f"[{t.name}]({_relative(t, relative_to)})" for t in self.tables)
            lines += [f"Tables: {links}.", ""]
        version = "quick" if self.quick else "full"
        times = f"wall time {self.wall_s:.1f} s, CPU time {self.cpu_s:.1f} s"
        lines += [f"*{version} run, seed {self.seed}, {times}.*", ""]
        return "\n".join(lines)


def _relative(path: Path, base: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), Path(base).resolve())).as_posix()


def comparison_table(rows: Iterable[Comparison]) -> str:
    """Markdown table with the columns Quantity | Thesis | Ours | Agrees, or, where a row has the value
    with the thesis's settings, Quantity | Thesis | Thesis settings here | Our settings here | Agrees |
    Explained by."""
    rows = list(rows)
    if not any(row.here is not None for row in rows):
        lines = ["| Quantity | Thesis | Ours | Agrees |", "|---|---|---|---|"]
        for row in rows:
            lines.append(f"| {row.quantity} | {row.thesis} | {row.ours} | {_verdict(row.agrees)} |")
        return "\n".join(lines)
    lines = [
        "| Quantity | Thesis | Thesis settings here | Our settings here | Agrees | Explained by |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        here = "" if row.here is None else row.here
        lines.append(
            f"| {row.quantity} | {row.thesis} | {here} | {row.ours} | {_verdict(row.agrees)} | {row.why} |"
        )
    return "\n".join(lines)


def settings_table(rows: Iterable[Sequence[str]]) -> str:
    """Markdown table of the settings that differ: Setting | Thesis | Ours | Why."""
    lines = ["| Setting | Thesis | Ours | Why ours differs |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(lines)


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Write a CSV table (floats with 6 significant digits); creates the folder. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for row in rows:
            writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    return path


def new_figure(ncols: int = 1, nrows: int = 1, size: tuple[float, float] = (5.0, 3.6)) -> Figure:
    """A Figure with an Agg canvas and ``nrows x ncols`` axes of ``size`` inches each."""
    figure = Figure(figsize=(size[0] * ncols, size[1] * nrows), layout="constrained")
    FigureCanvasAgg(figure)
    figure.subplots(nrows, ncols, squeeze=False)
    return figure


def save_figure(figure: Figure, path: Path, dpi: int = 110) -> Path:
    """Save a figure as PNG; creates the folder. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    return path


def section(
    name: str,
    summary: str,
    comparisons: Sequence[Comparison],
    verdict: str,
    tables: Sequence[Path],
    figures: Sequence[Path],
    start: float,
    seed: int,
    quick: bool,
) -> Section:
    """Experiment ``name``'s :class:`Section`, its wall time measured from ``start``
    (``time.perf_counter()``); its title is the registry's (:func:`studio.lab.experiments.run_experiments`
    sets it)."""
    return Section(
        name, "", summary, comparisons, verdict, tables, figures, time.perf_counter() - start, seed, quick
    )


def write_section(out: Path, section: Section) -> Path:
    """Write one section alone to ``out / f"{section.name}.md"``. Returns the path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{section.name}.md"
    path.write_text(section.markdown(out))
    return path


def write_report(
    out_dir: Path,
    sections: Sequence[Section],
    title: str = "RbD Studio: the lab report",
    settings: Sequence[Sequence[str]] = (),
    note: str = "",
) -> Path:
    """Assemble the sections into ``out_dir / "report.md"`` with a summary table of wall and CPU times and,
    first, a ``note`` on how the run went and the table of ``settings`` where ours differ from the thesis's
    (:func:`settings_table`).

    Returns the path of report.md.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = [f"# {title}", ""]
    if note:
        lines += [note, ""]
    if settings:
        lines += [
            "Where our settings differ from the thesis's, an experiment runs both: *thesis settings here* "
            "(its success test, exploration, stopping rules, spaces and IK as written, with our errata only) "
            "and *our settings here*.",
            "",
            settings_table(settings),
            "",
        ]
    lines += ["| Experiment | Agrees with the thesis | Wall time [s] | CPU time [s] |", "|---|---|---|---|"]
    for s in sections:
        lines.append(f"| {s.title} | {'yes' if s.agrees else 'partly'} | {s.wall_s:.1f} | {s.cpu_s:.1f} |")
    wall, cpu = sum(s.wall_s for s in sections), sum(s.cpu_s for s in sections)
    lines.append(f"| all | | {wall:.1f} | {cpu:.1f} |")
    lines.append("")
    lines += [s.markdown(out_dir) for s in sections]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path


def verdict_of(comparisons: Sequence[Comparison], agreement: str, difference: str) -> str:
    """One sentence: how many comparisons agree, on what, and where and why we differ (rows without a
    verdict are not counted)."""
    judged = [c for c in comparisons if c.agrees is not None]
    agreed = sum(bool(c.agrees) for c in judged)
    if agreed == len(judged):
        return f"All {agreed} comparisons with a verdict agree: {agreement}."
    return f"{agreed} of {len(judged)} comparisons agree: {agreement}; where we differ, {difference}."
