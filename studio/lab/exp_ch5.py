"""The chapter-5 experiments: the potential field with and without the repulsor over the 60 workspace
starts (fig. 5.4) and Taguchi learning of the repulsor (5.3.2, figs. 5.7-5.9); the learned DS (5.5,
figs. 5.10-5.11) is in :mod:`studio.lab.exp_learned_ds`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab import ch5_jobs as jobs
from studio.lab.ch45_jobs import workspace_starts
from studio.lab.exp_ch45 import fitted_model, sweep
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.tasks import box

REPULSOR_STARTS = (1, 5, 9)
"""Starts of the vertical line (1 = lowest) for 5.3.2: the way without a repulsor hits the obstacle there."""


def run_potential_field(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Fig. 5.4: mean fitness of the potential field (5.1) with and without the repulsor over the starts."""
    start, folder = time.perf_counter(), Path(out) / "potential-field"
    starts = workspace_starts(60)
    indices = [0, 15, 30, 45, 59] if quick else list(range(60))
    model = fitted_model("box", seed)
    kwargs = [{"model": model, "start": starts[i]} for i in indices]
    results = sweep(
        "potential-field",
        jobs.potential_job,
        kwargs,
        [f"start {i + 1}" for i in indices],
        seed,
        workers,
        scheduler,
    )
    rows = [
        [
            i + 1,
            r.value["with"]["fitness"],
            r.value["with"]["success"],
            r.value["without"]["fitness"],
            r.value["without"]["success"],
            r.value["with"]["reason"],
            r.value["without"]["reason"],
            r.seed,
        ]
        for i, r in zip(indices, results, strict=True)
    ]
    with_r, without = np.array([r[1] for r in rows]), np.array([r[3] for r in rows])
    figure = new_figure(1, 1, size=(7.0, 3.6))
    ax = figure.axes[0]
    ax.plot([r[0] for r in rows], with_r, "o", label="with the repulsor")
    ax.plot([r[0] for r in rows], without, "x", label="without")
    ax.set(title="potential field: fitness per start", xlabel="start", ylabel="fitness |r|", yscale="log")
    ax.legend(fontsize=8)
    tables = [
        write_csv(
            folder / "potential_field.csv",
            [
                "start",
                "fitness_with",
                "success_with",
                "fitness_without",
                "success_without",
                "reason_with",
                "reason_without",
                "seed",
            ],
            rows,
        )
    ]
    figures = [save_figure(figure, folder / "potential_field.png")]
    n_with, n_without = sum(r[2] for r in rows), sum(r[4] for r in rows)
    comparisons = [
        # Fitness is |reward| in hand-space units here: no verdict on the thesis's 139.5.
        Comparison("mean fitness with the repulsor", "139.5", f"{with_r.mean():.1f}", None),
        Comparison(
            "the repulsor lowers the mean fitness",
            "yes (fig. 5.4)",
            f"{with_r.mean():.1f} < {without.mean():.1f}",
            with_r.mean() < without.mean(),
        ),
        Comparison(
            "starts reaching the box, with / without",
            "most / fewer",
            f"{n_with}/{len(rows)} / {n_without}/{len(rows)}",
            n_with > n_without,
        ),
    ]
    summary = (
        f"The hand-space potential field (5.1), alpha = (0.4, 0.4, 0.2), from {len(indices)} of the 60 "
        "workspace "
        "starts of methods-60, with the obstacle's Gaussian repulsor (A_R 0.2, Sigma_R from its size plus "
        "4 cm, pointing away from the obstacle, no tangential part) and without it, no learning; one GMM "
        "(the thesis trained one per run). "
        "Fitness "
        "|r| of (4.14-4.15) in hand space [m, m/s], so its scale differs from the thesis's joint-space 139.5."
    )
    verdict = verdict_of(
        comparisons, "the repulsor avoids the obstacle from most starts without relearning", "see the CSV"
    )
    return section("potential-field", summary, comparisons, verdict, tables, figures, start, seed, quick)


def run_learned_repulsor(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 5.7-5.9: Taguchi learning of A_R and sigma_R for three starts, and each applied to the others."""
    start, folder = time.perf_counter(), Path(out) / "learned-repulsor"
    line = box.start_line(jobs.ROBOT, jobs.ARM, 23)
    chosen = [line[i - 1].tolist() for i in REPULSOR_STARTS]
    budget = 60 if quick else 300
    kwargs = [{"model": fitted_model("box", seed), "starts": chosen, "budget": budget}]
    value = sweep("learned-repulsor", jobs.repulsor_job, kwargs, ["three starts"], seed, 1, scheduler)[
        0
    ].value
    keys = [
        "start",
        "trials",
        "A_R0",
        "sigma_R0",
        "A_R",
        "sigma_R",
        "fitness_default",
        "success_default",
        "fitness_learned",
        "success_learned",
        "arm_success_default",
        "arm_success_learned",
    ]
    rows = [[REPULSOR_STARTS[row[k]] if k == "start" else row[k] for k in keys] for row in value["rows"]]
    cross = [[f"learned at {n}", *line] for n, line in zip(REPULSOR_STARTS, value["cross"], strict=True)]
    figure = new_figure(3, 1, size=(4.0, 3.6))
    centre = np.asarray(value["obstacle"])
    for ax, row in zip(figure.axes, value["rows"], strict=True):
        for label, path in (("default", row["path_default"]), ("learned", row["path_learned"])):
            p = np.asarray(path)
            ax.plot(p[:, 1], p[:, 2], label=label)
        ax.add_patch(obstacle_circle(centre[1:], value["radius"]))
        ax.set(title=f"start {REPULSOR_STARTS[row['start']]}", xlabel="y [m]", ylabel="z [m]", aspect="equal")
        ax.legend(fontsize=8)
    tables = [
        write_csv(folder / "learned_repulsor.csv", keys, rows),
        write_csv(
            folder / "cross_fitness.csv", ["parameters", *(f"start {n}" for n in REPULSOR_STARTS)], cross
        ),
    ]
    figures = [save_figure(figure, folder / "learned_repulsor.png")]
    improved = [r[8] <= r[6] + 1e-9 for r in rows]
    transfer = [
        value["cross"][i][j] >= value["cross"][j][j] - 1e-9 for i in range(3) for j in range(3) if i != j
    ]
    comparisons = [
        Comparison(
            "learning improves the fitness at each start",
            "yes (fig. 5.7)",
            f"{sum(improved)}/3",
            all(improved),
        ),
        Comparison(
            "learned repulsors reach the goal without contact",
            "yes",
            f"{sum(r[9] for r in rows)}/3",
            all(r[9] for r in rows),
        ),
        Comparison(
            "parameters learned at one start are no better elsewhere",
            "worse or equal (figs. 5.8-5.9)",
            f"{sum(transfer)}/6 pairs",
            all(transfer),
        ),
        Comparison(
            "learned repulsors on the simulated arm",
            "(not run)",
            f"{sum(r[11] for r in rows)}/3 reach the box (default {sum(r[10] for r in rows)}/3)",
            None,
        ),
    ]
    summary = (
        "Taguchi (L9, 2 parameters, alpha_red 0.8, F = 0.05, budget "
        f"{budget}) learns A_R in [0, 1] and an isotropic sigma_R in [0.02, 0.2] m of the obstacle's "
        "repulsor for "
        "three starts of the line (1, 5 and 9, where the way without a repulsor hits the obstacle; the "
        "default repulsor stops 4 cm short of the goal, near the obstacle), in hand space with the "
        "obstacle as a sphere of its half-diagonal "
        "(the thesis worked in 2-D); the learned repulsors are then applied to the other starts (figs. "
        "5.8-5.9) "
        "and on the simulated arm."
    )
    verdict = verdict_of(
        comparisons,
        "learning per start improves each and transfers badly, as in the thesis",
        "see the cross-fitness table",
    )
    return section("learned-repulsor", summary, comparisons, verdict, tables, figures, start, seed, quick)


def obstacle_circle(centre: np.ndarray, radius: float):
    """A red disc for an obstacle's section in a plot."""
    from matplotlib.patches import Circle

    return Circle(tuple(centre), radius, color="r", alpha=0.3)
