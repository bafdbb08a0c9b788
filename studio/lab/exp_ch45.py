"""The chapter-4 experiments on the box task (simulated HOAP-3, right arm) and their shared helpers.

nac-starts (figs. 4.11, 4.14, 4.17, 4.20); methods-60 (4.23-4.25) is in :mod:`studio.lab.exp_methods`, the
chapter-5 ones are in
:mod:`studio.lab.exp_ch5`, chess (A.2) in :mod:`studio.lab.exp_chess`. Each ``run_*`` builds its sweep of
:mod:`studio.lab.ch45_jobs`, writes CSV tables and PNG plots under ``out / name`` and returns its
:class:`~studio.lab.report.Section` with the thesis's figure beside ours.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from studio.lab import ch45_jobs as jobs
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.run_cache import CACHE_NAME, RunCache
from studio.lab.settings import SETTINGS
from studio.lab.sweep import Job, JobResult, ProgressBar, run_jobs, spawn_seeds
from studio.tasks import box

N_DEMOS = 26
"""Teacher demonstrations per model: the thesis's 26 kinesthetic ones (4.6; fig. 4.10 shows 12)."""
CACHED_ONLY = "STUDIO_LAB_CACHED_ONLY"
"""The environment variable that makes a cached sweep report its finished runs only, running nothing."""
CONFIGS = ((1, "convergence"), (1, "distance"), (2, "convergence"), (2, "threshold"))
"""(eNAC version, stopping condition) of figs. 4.11, 4.14, 4.17 and 4.20."""


@functools.lru_cache(maxsize=4)
def fitted_model(task: str, seed: int) -> dict:
    """The task's DSModel dict, fitted once per process and seed (4.8.1: 'trained the GMM only once')."""
    return jobs.box_model(N_DEMOS, seed) if task == "box" else jobs.chess_model(N_DEMOS, seed)


def sweep(
    label: str,
    fn: Callable[..., Any],
    kwargs: list[dict],
    names: list[str],
    seed: int,
    workers: int,
    scheduler: str | None,
    seeds: list[int] | None = None,
    cache: Path | None = None,
) -> list[JobResult]:
    """Run ``fn(**kwargs[i], seed=s_i)`` for every i with a progress bar; the seeds are ``seeds`` or spawned
    from ``seed``; with ``cache`` (a folder) the finished runs are kept in its ``runs.jsonl`` and reused, and
    with the environment's ``STUDIO_LAB_CACHED_ONLY=1`` only those come back (a partial report)."""
    seeds = spawn_seeds(seed, len(kwargs)) if seeds is None else seeds
    todo = [Job(fn, kw, s, n) for kw, s, n in zip(kwargs, seeds, names, strict=True)]
    store = None if cache is None else RunCache(Path(cache) / CACHE_NAME)
    missing = os.environ.get(CACHED_ONLY) != "1" or store is None
    bar = ProgressBar(label)
    return run_jobs(
        todo, workers=workers, scheduler=scheduler, on_progress=bar, cache=store, run_missing=missing
    )


def stats_of(values: Sequence[float]) -> tuple[float, float, float, float, float]:
    """Mean, standard deviation, median, first and third quartiles of ``values``."""
    v = np.asarray(values, float)
    q1, median, q3 = np.percentile(v, [25, 50, 75])
    return float(v.mean()), float(v.std()), float(median), float(q1), float(q3)


RUN_COLUMNS = ["setting", "version", "stopping", "start", "trials", "trials_to_success", "success", "reason",
               "first_success", "final_fitness", "seed"]  # fmt: skip
THESIS_TEXT = {
    "v1 distance stop: trials at the highest start": "1 (no RL needed, fig. 4.14)",
    "v2 threshold stop: trials at the highest start": "1 (no RL needed, fig. 4.20)",
    "v1: lowest start harder than the highest (figs. 4.11, 4.14)": "more trials low",
    "v2 threshold: the hardest start (fig. 4.20)": "in the middle of the line",
    "v2 converges in fewer trials than v1, both to convergence (4.6.2)": "v2 < v1",
    "v2 finds a solution in every run (4.6.2)": "every run",
}
"""The thesis's result for each quantity of nac-starts."""


def run_nac_starts(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 4.11, 4.14, 4.17, 4.20 in both settings: eNAC's trials over the 23 starts of the vertical
    line."""
    start, folder = time.perf_counter(), Path(out) / "nac-starts"
    line = [q.tolist() for q in box.start_line(jobs.ROBOT, jobs.ARM, 23)]
    indices, runs, budget = ([0, 11, 22], 2, 120) if quick else (list(range(23)), 10, 3000)
    model = fitted_model("box", seed)
    kwargs = [
        {"model": model, "start": line[i], "version": v, "stopping": st, "budget": budget, "setting": name}
        for name in SETTINGS
        for v, st in CONFIGS
        for i in indices
        for _ in range(runs)
    ]
    names = [
        f"{k['setting']} v{k['version']} {k['stopping']} start {line.index(k['start']) + 1}" for k in kwargs
    ]
    results = sweep("nac-starts", jobs.nac_start_job, kwargs, names, seed, workers, scheduler, cache=folder)
    rows = []
    for res in results:
        v, kw = res.value, res.kwargs
        rows.append([kw["setting"], kw["version"], kw["stopping"], line.index(kw["start"]) + 1, v["trials"],
                     v["trials_to_success"] or "", v["success"], v["reason"], v["first_success"],
                     v["final_fitness"], res.seed])  # fmt: skip
    figure, stats, measures = new_figure(2, 2), [], {}
    for name in SETTINGS:
        mine = [r[1:] for r in rows if r[0] == name]
        per = {}
        for (version, stopping), ax in zip(CONFIGS, figure.axes, strict=True):
            for i in indices:
                these = [r for r in mine if r[0] == version and r[1] == stopping and r[2] == i + 1]
                per[(version, stopping, i + 1)] = stats_of([r[3] for r in these])
                stats.append([name, version, stopping, i + 1, *per[(version, stopping, i + 1)],
                              sum(r[5] for r in these)])  # fmt: skip
            x = [i + 1 for i in indices]
            mean = [per[(version, stopping, k)][0] for k in x]
            std = [per[(version, stopping, k)][1] for k in x]
            ax.errorbar(x, mean, yerr=std, fmt="o-", capsize=3, label=f"{name} settings")
            ax.set(title=f"eNAC v{version}, {stopping} stop", xlabel="start (1 = lowest)", ylabel="trials")
            ax.legend(fontsize=8)
        measures[name] = _measures(mine, per, indices)
    tables = [
        write_csv(folder / "nac_runs.csv", RUN_COLUMNS, rows),
        write_csv(
            folder / "nac_starts.csv",
            ["setting", "version", "stopping", "start", "mean", "std", "median", "q1", "q3", "successes"],
            stats,
        ),
    ]
    figures = [save_figure(figure, folder / "nac_starts.png")]
    comparisons = []
    for quantity, text in THESIS_TEXT.items():
        (here, here_ok), (ours, ours_ok) = measures["thesis"][quantity], measures["ours"][quantity]
        why = "" if here_ok == ours_ok else "nac, nac_convergence, tau"
        comparisons.append(Comparison(quantity, text, ours, here_ok, here, why))
    summary = (
        f"eNAC from {len(indices)} of the 23 starts on the vertical line ({runs} runs each, budget "
        f"{budget} trials; the thesis: 22 runs, 10 000), box and obstacle fixed, the DS model fitted once "
        f"on {N_DEMOS} teacher demonstrations. Version 1 (4.6.1): gamma v1, the motion stops at T, reward "
        "(4.13) on the modulation alone, plain gradient steps (4.29); version 2 (4.6.2): gamma v2, reward "
        "(4.14-4.15) on the simulated states, Rprop (4.30-4.31). Stopping: convergence of the reward slope "
        "(4.34), distance (the box reached without contact) or the threshold R_t = "
        f"{jobs.REWARD_THRESHOLD:g} (4.35). Thesis settings: exploration by the noisy profile (4.12), one "
        "regression per mu_k, updates when w is steady, (4.34) over 10 updates below 0.1, tau 35; ours: "
        "parameter-space exploration, an update at least every 30 episodes, (4.34) over 5 updates below "
        "0.5, tau 70. A run that never succeeds counts its whole budget, as the thesis's 10 000."
    )
    verdict = verdict_of(
        comparisons,
        "the highest starts need no learning, as in the thesis",
        "the settings in the last column explain it where the two settings disagree; our line's geometry "
        "(the obstacle blocks most of the lower starts) and the budget cap of failed runs shape the rest",
    )
    return section("nac-starts", summary, comparisons, verdict, tables, figures, start, seed, quick)


def _measures(rows: list, per: dict, indices: list[int]) -> dict[str, tuple[str, bool]]:
    """Each quantity of :data:`THESIS_TEXT` for one setting's ``rows`` (version, stopping, start, trials,
    to_success, success, ...): what we show, and whether it matches the thesis."""
    top, low = indices[-1] + 1, indices[0] + 1
    hardest = max((i + 1 for i in indices), key=lambda k: per[(2, "threshold", k)][0])
    converged = {v: np.mean([r[3] for r in rows if r[0] == v and r[1] == "convergence"]) for v in (1, 2)}
    v2 = [r for r in rows if r[0] == 2]
    return dict(
        zip(
            THESIS_TEXT,
            [
                (f"{per[(1, 'distance', top)][0]:.0f}", per[(1, "distance", top)][0] == 1),
                (f"{per[(2, 'threshold', top)][0]:.0f}", per[(2, "threshold", top)][0] == 1),
                (f"{per[(1, 'distance', low)][0]:.0f} vs {per[(1, 'distance', top)][0]:.0f}",
                 per[(1, "distance", low)][0] > per[(1, "distance", top)][0]),
                (f"start {hardest} ({per[(2, 'threshold', hardest)][0]:.0f} trials)",
                 len(indices) // 3 < hardest <= 2 * len(indices) // 3 + 1),
                (f"v2 {converged[2]:.0f}, v1 {converged[1]:.0f}", converged[2] < converged[1]),
                (f"{sum(r[5] for r in v2)}/{len(v2)}", all(r[5] for r in v2)),
            ],
            strict=True,
        )
    )  # fmt: skip
