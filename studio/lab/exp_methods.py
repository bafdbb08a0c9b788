"""methods-60 (figs. 4.23-4.25): NAC vs Taguchi vs CMA-ES over 60 workspace starts, in the thesis's settings
and in ours (:mod:`studio.lab.settings`).

Every run goes to its method's convergence and counts on the way the trials to the first reached trial, to
R_t (4.35) and to convergence, so one run gives every stopping rule's count: the thesis's 1716 is Taguchi to
convergence.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab import ch45_jobs as jobs
from studio.lab import methods_why as why
from studio.lab.exp_ch45 import N_DEMOS, fitted_model, stats_of, sweep
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import SETTINGS, WHY
from studio.lab.sweep import keyed_seed

METHOD_RUNS = {"taguchi": 1, "nac": 10, "cmaes": 10}
"""Runs per start of the full run: the thesis's 10 for eNAC (4.8.1) and for CMA-ES (not in the thesis, run as
eNAC is); Taguchi draws nothing at random (its arrays are fixed), so its 10 runs would be one run repeated
and one is run."""
QUICK_RUNS = {"taguchi": 1, "nac": 2, "cmaes": 2}
BUDGETS = {"taguchi": 2500, "nac": 3000, "cmaes": 3000}
QUICK_BUDGETS = {"taguchi": 300, "nac": 150, "cmaes": 150}
COLUMNS = [
    "setting",
    "method",
    "start",
    "trials",
    "to_reached",
    "to_threshold",
    "to_convergence",
    "success",
    "reason",
    "first_success",
    "first_fitness",
    "final_fitness",
    "seed",
    "run",
]
SUMMARY = [
    "setting",
    "method",
    "runs",
    "to_convergence_mean",
    "to_convergence_std",
    "to_reached_mean",
    "to_threshold_mean",
    "to_threshold_std",
    "fitness_mean",
    "fitness_std",
    "successes",
]


def _count(value: int | None, budget: int) -> int:
    """A count, or the budget where the run never got there (as the thesis's 10 000)."""
    return budget if value is None else int(value)


def run_methods(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 4.23-4.25 in both settings: trials (to each stopping rule) and final fitness per start."""
    start, folder = time.perf_counter(), Path(out) / "methods-60"
    starts = jobs.workspace_starts(60)
    indices = [0, 20, 40] if quick else list(range(60))
    runs, budgets = (QUICK_RUNS, QUICK_BUDGETS) if quick else (METHOD_RUNS, BUDGETS)
    model = fitted_model("box", seed)
    plan = sorted(
        [(name, m, i, run) for run in range(max(runs.values())) for i in indices for name in SETTINGS
         for m, n in runs.items() if run < n],
        key=lambda p: (p[1] == "cmaes" and p[3] > 0, p[3]),
    )  # fmt: skip
    # Run-major, so that a sweep cut short holds whole runs over every start; CMA-ES (no thesis figure)
    # repeats after the thesis's methods.
    kwargs = [
        {"model": model, "start": starts[i], "method": m, "budget": budgets[m], "setting": name}
        for name, m, i, _ in plan
    ]
    names = [f"{name} {m} start {i + 1} run {run + 1}" for name, m, i, run in plan]
    seeds = [keyed_seed(seed, i, run) for _, _, i, run in plan]
    results = sweep("methods-60", jobs.method_job, kwargs, names, seed, workers, scheduler, seeds, folder)
    run_of = {n: p[3] for n, p in zip(names, plan, strict=True)}
    rows = []
    for r in results:
        run = run_of[r.name]
        v, k = r.value, r.kwargs
        counts = [v[c] or "" for c in ("trials_to_success", "trials_to_threshold", "trials_to_convergence")]
        rows.append(
            [
                k["setting"],
                k["method"],
                starts.index(k["start"]) + 1,
                v["trials"],
                *counts,
                v["success"],
                v["reason"],
                v["first_success"],
                v["first_fitness"],
                v["final_fitness"],
                r.seed,
                run + 1,
            ]
        )
    stats, s, figure, converged_by = [], {}, new_figure(2, 2), {}
    for row_axes, name in zip(np.asarray(figure.axes).reshape(2, 2), SETTINGS, strict=True):
        for m in runs:
            mine = [r for r in rows if r[0] == name and r[1] == m]
            b = budgets[m]
            converged = [_count(r[6] or None, b) for r in mine]
            if m == "taguchi":
                converged_by[name] = converged
            reached = [_count(r[4] or None, b) for r in mine]
            threshold = [_count(r[5] or None, b) for r in mine]
            final = [r[11] for r in mine]
            s[(name, m)] = (
                *stats_of(converged)[:2],
                np.mean(reached),
                *stats_of(threshold)[:2],
                *stats_of(final)[:2],
            )
            stats.append([name, m, len(mine), *s[(name, m)], sum(r[7] for r in mine)])
            row_axes[0].plot([r[2] for r in mine], converged, "o", label=m, alpha=0.7)
            row_axes[1].plot([r[2] for r in mine], final, "o", label=m, alpha=0.7)
        row_axes[0].set(title=f"{name} settings: trials to convergence", xlabel="start", ylabel="trials")
        row_axes[1].set(title=f"{name} settings: final fitness |r|", xlabel="start", yscale="log")
        for ax in row_axes:
            ax.legend(fontsize=8)
    tables = [
        write_csv(folder / "methods_runs.csv", COLUMNS, rows),
        write_csv(folder / "methods_summary.csv", SUMMARY, stats),
    ]
    figures = [save_figure(figure, folder / "methods_60.png")]
    comparisons = _comparisons(s, quick, converged_by)
    partial = (
        "" if len(results) == len(plan) else f"**Partial: {len(results)} of the {len(plan)} runs finished.** "
    )
    summary = partial + (
        f"{len(indices)} starts on a 3 x 4 x 5 grid of hand positions in the workspace around the start "
        f"line; the DS model fitted once on {N_DEMOS} teacher demonstrations. Each run goes to its method's "
        "convergence: Taguchi on L54 (55 rollouts an iteration, alpha_red 0.8) until |f_ref(q) - "
        "f_ref(q-1)| < 0.05 (4.48) and R_q / R_1 < 1e-3; eNAC until the reward slope flattens (4.34); CMA-ES "
        "(not in the thesis) by Taguchi's test: its best fitness per generation steady within F = 0.05 and "
        "its step sigma max sqrt(C_ii) shrunk below 1e-3 of sigma0; "
        f"budgets {budgets}; runs per start {runs}. Each run counts the trials to the "
        f"first trial that reached the box, to R_t = {jobs.REWARD_THRESHOLD:g} (4.35) and to convergence; "
        "a count never reached is the budget. Thesis settings: eNAC explores by (4.12) with the angle "
        "test alone, one regression per mu_k; tau 35. Ours: "
        + WHY["nac"]
        + "; tau 70. Fitness is |r| of (4.14-4.15) in "
        "joint space (4.41), our reward scale."
    )
    verdict = verdict_of(
        comparisons,
        "the thesis has Taguchi converge in about 1,700 trials and end better than eNAC",
        "the settings named in the last column explain it",
    )
    return section("methods-60", summary, comparisons, verdict, tables, figures, start, seed, quick)


def _comparisons(s: dict, quick: bool, converged: dict[str, list[int]]) -> list[Comparison]:
    """Thesis figure | thesis settings here | our settings here, per quantity of figs. 4.23-4.25 (the counts
    are not judged in a quick run: its budgets cap them), each with the named differences that explain it
    (:mod:`studio.lab.methods_why`); ``converged``: Taguchi's trials to convergence per setting."""

    def pair(method: str, i: int, j: int, digits: int = 0) -> tuple[str, str]:
        return tuple(f"{s[(n, method)][i]:.{digits}f} ({s[(n, method)][j]:.{digits}f})" for n in SETTINGS)

    t = "thesis"
    tau, plain, nac = why.differing("taguchi"), why.differing("taguchi", only=False), why.named("nac")
    fit = {
        n: (s[(n, "taguchi")][5], s[(n, "nac")][5], s[(n, "taguchi")][6], s[(n, "nac")][6]) for n in SETTINGS
    }
    worse = {n: fit[n][1] > fit[n][0] for n in SETTINGS}
    narrow = {n: fit[n][2] < fit[n][3] for n in SETTINGS}
    nac_agrees = None if quick else abs(s[(t, "nac")][3] - 1556) < 0.5 * 1556
    taguchi_agrees = None if quick else abs(s[(t, "taguchi")][0] - 1716) < 0.5 * 1716
    yes_no = {n: (str(worse[n]), str(narrow[n])) for n in SETTINGS}
    cases = [
        ("NAC trials to R_t, mean (std)", "1556 (1801)", pair("nac", 3, 4), nac_agrees,
         why.nac_to_threshold()),
        ("Taguchi trials to convergence, mean (std)", "1716 (592)", pair("taguchi", 0, 1), taguchi_agrees,
         why.taguchi_spread(converged, taguchi_agrees)),
        ("Taguchi trials to R_t, mean (std)", "(not reported)", pair("taguchi", 3, 4), None, tau),
        ("CMA-ES trials to convergence, mean (std)", "(not run)", pair("cmaes", 0, 1), None,
         f"cmaes (its stop; not in the thesis); between the settings: {why.differing('cmaes')}"),
        ("NAC final fitness, mean (std)", "142 (194)", pair("nac", 5, 6, 1), None, why.SCALE),
        ("Taguchi final fitness, mean (std)", "14 (2.7)", pair("taguchi", 5, 6, 1), None,
         f"{tau}; and the reward scale"),
        ("NAC's final fitness worse than Taguchi's", "142 > 14", (yes_no[t][0], yes_no["ours"][0]), worse[t],
         why.against_thesis(worse, True, f"{plain}: Taguchi ends at {fit[t][0]:.1f} (ours "
                            f"{fit['ours'][0]:.1f}), eNAC at {fit[t][1]:.1f}", nac)),
        ("Taguchi's final fitness spread smaller than NAC's", "2.7 < 194", (yes_no[t][1], yes_no["ours"][1]),
         narrow[t], why.against_thesis(narrow, True, f"{plain}: Taguchi's std {fit[t][2]:.1f} (ours "
                                       f"{fit['ours'][2]:.1f}), eNAC's {fit[t][3]:.1f}", nac)),
    ]  # fmt: skip
    return [
        Comparison(q, thesis, ours, agrees, here, cell) for q, thesis, (here, ours), agrees, cell in cases
    ]
