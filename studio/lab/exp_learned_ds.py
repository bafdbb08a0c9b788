"""learned-ds (5.4-5.5, figs. 5.10-5.11): the learned DS beside the VITE DS it learned, and Taguchi on its
output centres around an obstacle, in the thesis's setting (the DS of 5.6-5.10 alone) and ours (a spring to
the goal added, :mod:`studio.lab.settings`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab import ch5_jobs as jobs
from studio.lab.exp_ch5 import obstacle_circle
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import OURS, SETTINGS
from studio.lab.sweep import Job, ProgressBar, run_jobs, spawn_seeds

KEYS = [
    "start",
    "vite_error",
    "learned_error",
    "vite_time",
    "learned_time",
    "path_gap",
    "collided_first",
    "fitness_first",
    "trials",
    "success",
    "fitness_final",
    "collided_final",
    "distance_final",
]


def run_learned_ds(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 5.10-5.11 in both settings: the learned DS's reach and Taguchi on its output centres."""
    start, folder = time.perf_counter(), Path(out) / "learned-ds"
    n_demos, n_starts, budget = (6, 1, 60) if quick else (10, 3, 2000)
    job_seed = spawn_seeds(seed, 1)[0]  # the same demonstrations and starts in both settings
    todo = [
        Job(jobs.learned_ds_job, {"n_demos": n_demos, "n_starts": n_starts, "budget": budget, "setting": n},
            job_seed, n)
        for n in SETTINGS
    ]  # fmt: skip
    results = run_jobs(todo, workers=workers, scheduler=scheduler, on_progress=ProgressBar("learned-ds"))
    values = {r.kwargs["setting"]: r.value for r in results}
    rows = [[name, *[r[k] for k in KEYS]] for name, v in values.items() for r in v["rows"]]
    figure = new_figure(3, 1, size=(4.0, 3.4))
    r0 = values["thesis"]["rows"][0]
    t = np.asarray(r0["t"])
    for label, key in (("VITE", "vite"), ("learned DS", "learned")):
        figure.axes[0].plot(t, np.linalg.norm(r0[key], axis=1), label=label)
        figure.axes[1].plot(t, np.linalg.norm(r0[f"{key}_speed"], axis=1), label=label)
    figure.axes[0].set(title="distance to the goal", xlabel="t [s]", ylabel="|x| [m]")
    figure.axes[1].set(title="speed", xlabel="t [s]", ylabel="|x.| [m/s]")
    ax = figure.axes[2]
    ax.plot(*np.asarray(r0["first_path"])[:, 1:].T, label="before")
    for name, v in values.items():
        ax.plot(*np.asarray(v["rows"][0]["best_path"])[:, 1:].T, label=f"after Taguchi ({name})")
    ax.add_patch(obstacle_circle(np.asarray(r0["obstacle"])[1:], 0.02))
    ax.set(title="obstacle on the way (fig. 5.11)", xlabel="y [m]", ylabel="z [m]", aspect="equal")
    for a in figure.axes:
        a.legend(fontsize=8)
    tables = [write_csv(folder / "learned_ds.csv", ["setting", *KEYS], rows)]
    figures = [save_figure(figure, folder / "learned_ds.png")]
    by = {name: [r[1:] for r in rows if r[0] == name] for name in SETTINGS}

    def each(name: str, text) -> str:
        return "; ".join(text(r) for r in by[name])

    th, ou = by["thesis"], by["ours"]
    comparisons = [
        Comparison(
            "learned DS converges like the VITE DS",
            "very similar convergence times (fig. 5.10)",
            each("ours", lambda r: f"{r[4]:.2f} s vs {r[3]:.2f} s"),
            all(np.isfinite(r[4]) and abs(r[4] - r[3]) < 0.5 * r[3] for r in th),
            each("thesis", lambda r: f"{r[4]:.2f} s vs {r[3]:.2f} s"),
        ),
        Comparison(
            "after Taguchi the reach avoids the obstacle",
            "no contact (fig. 5.11)",
            f"{sum(not r[11] for r in ou)}/{len(ou)}",
            not any(r[11] for r in th),
            f"{sum(not r[11] for r in th)}/{len(th)} (blocked before: {sum(r[6] for r in th)})",
        ),
        Comparison(
            "... and ends at the goal (< 2 cm)",
            "reaches the goal (fig. 5.11)",
            each("ours", lambda r: f"{r[12] * 100:.1f} cm"),
            all(r[9] for r in th),
            each("thesis", lambda r: f"{r[12] * 100:.1f} cm"),
            "learned_spring",
        ),
        Comparison(
            "fitness before -> after",
            "(a figure only)",
            each("ours", lambda r: f"{r[7]:.1f} -> {r[10]:.1f}"),
            all(r[10] < r[7] for r in th),
            each("thesis", lambda r: f"{r[7]:.1f} -> {r[10]:.1f}"),
        ),
    ]
    summary = (
        f"A GMM (K = 5) on [x, x., x..] of {n_demos} VITE reaches (alpha 4, beta 1) to the origin from "
        "starts within 3 cm of a reference point 15 cm to the side and 12 cm above the goal (5.5); the "
        f"learned DS integrated step by step from {n_starts} new start(s), beside VITE's own reach. Then a "
        "sphere (2 cm) on the straight way, and Taguchi (L54, the smallest array with 15 3-level columns; "
        f"15 centres, bounds +-1 m/s^2, budget {budget}) on the output centres (5.5.1) until complete "
        "convergence (4.48 and the range shrunk), 6 s of motion, success: no contact and within 2 cm of "
        "the goal. Thesis setting: the learned DS of (5.6)-(5.10) alone; ours adds a spring of "
        f"{OURS.learned_spring:g} s^-2 to the goal (without it a changed centre moves the equilibrium off "
        "the goal)."
    )
    verdict = verdict_of(
        comparisons,
        "the learned DS reproduces the VITE reach and Taguchi bends it around the obstacle",
        "the setting in the last column explains it (with the spring, Taguchi's centres pull against it)",
    )
    return section("learned-ds", summary, comparisons, verdict, tables, figures, start, seed, quick)
