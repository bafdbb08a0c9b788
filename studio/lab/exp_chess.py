"""The chess task over 23 starts on a horizontal line (appendix A.1-A.2, fig. A.2), simulated HOAP-3.

eNAC relearns the hand-speed model with the forbidden volume V beside the piece, reward (A.1)-(A.2)
(:class:`studio.lab.ch45_problems.ForbiddenVolumeProblem`), until the hand avoided V and ends on the piece.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab import ch45_jobs as jobs
from studio.lab.exp_ch45 import N_DEMOS, fitted_model, stats_of, sweep
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.tasks import chess


def run_chess(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Fig. A.2: eNAC on the chess task over 23 starts on a horizontal line, forbidden volume V (A.1-A.2)."""
    start, folder = time.perf_counter(), Path(out) / "chess"
    line = [q.tolist() for q in chess.start_line(jobs.ROBOT, jobs.ARM, 23)]
    indices, runs, budget = ([0, 11, 22], 1, 60) if quick else (list(range(23)), 3, 1000)
    model = fitted_model("chess", seed)
    kwargs = [{"model": model, "start": line[i], "budget": budget} for i in indices for _ in range(runs)]
    names = [f"chess start {line.index(k['start']) + 1}" for k in kwargs]
    results = sweep("chess", jobs.chess_job, kwargs, names, seed, workers, scheduler)
    rows = [
        [
            line.index(r.kwargs["start"]) + 1,
            r.value["trials"],
            r.value["success"],
            r.value["reason"],
            r.value["first_success"],
            r.value["steps_in_V_first"],
            r.value["final_fitness"],
            r.seed,
        ]
        for r in results
    ]
    stats = []
    for i in indices:
        mine = [r for r in rows if r[0] == i + 1]
        stats.append(
            [i + 1, *stats_of([r[1] for r in mine]), sum(r[2] for r in mine), mine[0][4], mine[0][5]]
        )
    figure = new_figure(1, 1, size=(7.0, 3.6))
    ax = figure.axes[0]
    ax.errorbar(
        [s[0] for s in stats],
        [s[3] for s in stats],
        yerr=[[s[3] - s[4] for s in stats], [s[5] - s[3] for s in stats]],
        fmt="o-",
        capsize=3,
    )
    ax.set(title="chess: trials to success (median, IQR)", xlabel="start (1 = in front)", ylabel="trials")
    tables = [
        write_csv(
            folder / "chess_runs.csv",
            [
                "start",
                "trials",
                "success",
                "reason",
                "first_success",
                "steps_in_V_first",
                "final_fitness",
                "seed",
            ],
            rows,
        ),
        write_csv(
            folder / "chess_starts.csv",
            ["start", "mean", "std", "median", "q1", "q3", "successes", "first_success", "steps_in_V_first"],
            stats,
        ),
    ]
    figures = [save_figure(figure, folder / "chess_starts.png")]
    no_rl = [s[0] for s in stats if s[7]]
    comparisons = [
        Comparison("some starts need no learning", "yes", f"{len(no_rl)} of {len(indices)}", bool(no_rl)),
        Comparison(
            "which starts are solved at the first trial",
            "10-14 (in front of the piece)",
            str(no_rl or "none"),
            bool(no_rl) and all(10 <= k <= 14 for k in no_rl),
        ),
        Comparison(
            "starts that need learning solve it",
            "most, failures near the joint limits",
            f"{sum(r[2] for r in rows)}/{len(rows)} runs",
            sum(r[2] for r in rows) >= 0.5 * len(rows),
        ),
        Comparison(
            "mean trials over the starts",
            "small except near the joint limits",
            f"{np.mean([r[1] for r in rows]):.0f} (budget {budget})",
            None,
        ),
    ]
    summary = (
        f"The chess piece fixed with the forbidden volume V on both its sides; {len(indices)} of the 23 "
        "starts on a "
        f"horizontal line from in front of the robot to its right, {runs} runs each (the thesis: 11), budget "
        f"{budget}. The hand-space DS modulated by the speed profile of {N_DEMOS} teacher demonstrations "
        "(grasps from "
        "above), eNAC on the 15 output means, reward (A.1)-(A.2) with c = (0.1, 10, 100); a run stops "
        "when the hand "
        "avoided V and ends on the grasp point."
    )
    verdict = verdict_of(
        comparisons,
        "some starts need no learning and eNAC solves most of the others within its budget",
        "our teacher grasps from above, so the plain DS comes down through V from the starts in front "
        "(the thesis's robot came straight in there) and the starts on the side pass without RL",
    )
    return section("chess", summary, comparisons, verdict, tables, figures, start, seed, quick)
