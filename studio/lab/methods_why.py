"""The "explained by" cells of methods-60 (figs. 4.23-4.25), built from the settings' named differences.

Each cell names the :class:`~studio.lab.settings.Setting` fields that differ between the two settings and that
the method's runs read (:data:`USES`), with their values from :func:`~studio.lab.settings.differences`, so a
regenerated report keeps them and a changed setting changes them; the counts come from the run.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence

from studio.arm.reaching import REWARD_THRESHOLD
from studio.lab.settings import OURS, THESIS, differences

USES: Mapping[str, tuple[str, ...]] = {
    "nac": ("nac", "nac_convergence", "tau"),
    "taguchi": ("taguchi", "tau"),
    "cmaes": ("tau",),
}
"""The Setting fields each method's runs read (:func:`~studio.lab.ch45_jobs.method_job`)."""
SCALE = r"reward scale: \|r\| of (4.14-4.15) in our units, not comparable in size with the thesis's"
"""(Its bars escaped for the markdown table.)"""


def named(field: str) -> str:
    """``field`` with the thesis's and our values ("tau (35.0 against 70.0)"), or ours alone where the
    thesis's is long ("nac (ours: exploration parameter, max_episodes 30)")."""
    shown = {f: (t, o) for f, t, o, _ in differences()}
    thesis, ours = shown[field]
    return f"{field} ({thesis} against {ours})" if len(thesis) <= 20 else f"{field} (ours: {ours})"


def differing(method: str, only: bool = True) -> str:
    """The named differences ``method``'s runs read (with ``only``: and that it is the only one)."""
    fields = [f for f in USES[method] if getattr(THESIS, f) != getattr(OURS, f)]
    if not fields:
        return "none: the settings are the same for these runs"
    alone = only and len(fields) == 1
    return ", ".join(named(f) for f in fields) + (", the only setting these runs differ by" if alone else "")


def taguchi_spread(converged: Mapping[str, Sequence[int]], mean_agrees: bool | None) -> str:
    """Why Taguchi's trials to convergence vary so little: the range test holds most runs to one count."""
    every = [c for counts in converged.values() for c in counts]
    if not every:
        return ""
    count = Counter(every).most_common(1)[0][0]
    held = {n: sum(c == count for c in counts) for n, counts in converged.items()}
    others = sorted({c for c in converged["thesis"] if c != count})
    span = "" if not others else f"{others[0]}" if len(others) == 1 else f"{others[0]}-{others[-1]}"
    rest = f" (the others {span})" if others else ""
    mean = {True: "the mean agrees; ", False: "the mean differs; ", None: ""}[mean_agrees]
    return (
        f"{mean}the spread is small because the range test R_q / R_1 < {THESIS.taguchi['range_tolerance']:g} "
        f"(taguchi, the same in both) holds a run to {count} trials once the centre keeps winning: "
        f"{held['ours']} of {len(converged['ours'])} runs in ours, {held['thesis']} of "
        f"{len(converged['thesis'])} in the thesis settings{rest}"
    )


def nac_to_threshold() -> str:
    """Why eNAC's trials to R_t differ from the thesis's."""
    return (
        f"thesis settings: R_t = {REWARD_THRESHOLD:g} is set on our reward scale (the thesis sets R_t "
        f"empirically); ours: {named('nac')}"
    )


def against_thesis(result: Mapping[str, bool], expected: bool, thesis_part: str, ours_part: str) -> str:
    """The settings' parts of a yes/no row, for each setting whose answer is not the thesis's."""
    parts = [f"thesis settings: {thesis_part}"] if result["thesis"] != expected else []
    parts += [f"ours: {ours_part}"] if result["ours"] != expected else []
    return "; ".join(parts)
