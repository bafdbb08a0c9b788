"""The chess task over 23 starts on a horizontal line (appendix A.1-A.2, fig. A.2), simulated HOAP-3.

eNAC relearns the speed model with the forbidden volume V beside the piece, reward (A.1)-(A.2)
(:class:`studio.lab.ch45_problems.ForbiddenVolumeProblem`), until the hand avoided V and ends on the piece:
in joint space as A.1 does (the thesis setting) and in hand space (ours).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab import ch45_jobs as jobs
from studio.lab.exp_ch45 import N_DEMOS, fitted_model, stats_of, sweep
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import SETTINGS
from studio.tasks import chess

RUN_COLUMNS = ["setting", "start", "trials", "success", "reason", "first_success", "steps_in_V_first",
               "final_fitness", "seed"]  # fmt: skip


def run_chess(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Fig. A.2 in both settings: eNAC on the chess task over 23 starts on a horizontal line, forbidden
    volume V (A.1-A.2); the DS in joint space (A.1, thesis) or hand space (ours)."""
    start, folder = time.perf_counter(), Path(out) / "chess"
    line = [q.tolist() for q in chess.start_line(jobs.ROBOT, jobs.ARM, 23)]
    indices, runs, budget = ([0, 11, 22], 1, 60) if quick else (list(range(23)), 10, 1000)
    model = fitted_model("chess", seed)
    kwargs = [
        {"model": model, "start": line[i], "budget": budget, "setting": name}
        for name in SETTINGS
        for i in indices
        for _ in range(runs)
    ]
    names = [f"chess {k['setting']} start {line.index(k['start']) + 1}" for k in kwargs]
    results = sweep("chess", jobs.chess_job, kwargs, names, seed, workers, scheduler, cache=folder)
    rows = [
        [r.kwargs["setting"], line.index(r.kwargs["start"]) + 1, r.value["trials"], r.value["success"],
         r.value["reason"], r.value["first_success"], r.value["steps_in_V_first"], r.value["final_fitness"],
         r.seed]
        for r in results
    ]  # fmt: skip
    stats, figure = [], new_figure(1, 1, size=(7.0, 3.6))
    for name in SETTINGS:
        mine_stats = []
        for i in indices:
            mine = [r[1:] for r in rows if r[0] == name and r[1] == i + 1]
            if not mine:  # not run yet: a partial report from the cache (STUDIO_LAB_CACHED_ONLY)
                continue
            mine_stats.append([name, i + 1, *stats_of([r[1] for r in mine]), sum(r[2] for r in mine),
                               mine[0][4], mine[0][5]])  # fmt: skip
        stats += mine_stats
        figure.axes[0].errorbar(
            [s[1] for s in mine_stats],
            [s[4] for s in mine_stats],
            yerr=[[s[4] - s[5] for s in mine_stats], [s[6] - s[4] for s in mine_stats]],
            fmt="o-",
            capsize=3,
            label=f"{name} settings ({SETTINGS[name].chess_space} space)",
        )
    figure.axes[0].set(title="chess: trials to success (median, IQR)", xlabel="start (1 = in front)",
                       ylabel="trials")  # fmt: skip
    figure.axes[0].legend(fontsize=8)
    tables = [
        write_csv(folder / "chess_runs.csv", RUN_COLUMNS, rows),
        write_csv(
            folder / "chess_starts.csv",
            [
                "setting",
                "start",
                "mean",
                "std",
                "median",
                "q1",
                "q3",
                "successes",
                "first_success",
                "steps_in_V_first",
            ],
            stats,
        ),  # fmt: skip
    ]
    figures = [save_figure(figure, folder / "chess_starts.png")]
    no_rl = {n: [s[1] for s in stats if s[0] == n and s[8]] for n in SETTINGS}
    in_v = {n: [s[1] for s in stats if s[0] == n and s[9] > 0] for n in SETTINGS}
    solved = {n: (sum(r[3] for r in rows if r[0] == n), sum(r[0] == n for r in rows)) for n in SETTINGS}
    mean = {n: np.mean([r[2] for r in rows if r[0] == n] or [np.nan]) for n in SETTINGS}
    comparisons = [
        Comparison("some starts need no learning", "yes", f"{len(no_rl['ours'])} of {len(indices)}",
                   bool(no_rl["thesis"]), f"{len(no_rl['thesis'])} of {len(indices)}", "chess_space"),
        Comparison("starts whose first trial enters V", "the first ones (1-3)", str(in_v["ours"] or "none"),
                   bool(in_v["thesis"]) and max(in_v["thesis"]) <= 3 if in_v["thesis"] else False,
                   str(in_v["thesis"] or "none"), "chess_space"),
        Comparison("starts that need learning solve it", "most, failures near the joint limits",
                   "{}/{} runs".format(*solved["ours"]), solved["thesis"][0] >= 0.5 * solved["thesis"][1],
                   "{}/{} runs".format(*solved["thesis"]), "nac"),
        Comparison("mean trials over the starts", "small except near the joint limits",
                   f"{mean['ours']:.0f} (budget {budget})", None, f"{mean['thesis']:.0f}", "nac"),
    ]  # fmt: skip
    partial = (
        ""
        if len(results) == len(kwargs)
        else f"**Partial: {len(results)} of the {len(kwargs)} runs finished.** "
    )
    summary = partial + (
        f"The chess piece fixed with the forbidden volume V on both its sides; {len(indices)} of the 23 "
        f"starts on a horizontal line from in front of the robot to its right, {runs} runs each (the "
        f"thesis: 11), budget {budget}. The DS modulated by the speed profile of {N_DEMOS} teacher "
        "demonstrations (grasps from above), eNAC on the output means, reward (A.1)-(A.2) with c = (0.1, "
        "10, 100) in the DS's space (P_t on the hand in V); a run stops when the hand avoided V and ends on "
        "the grasp point. Thesis setting: the chapter-4 joint-space DS (A.1), eNAC with (4.12); ours: the "
        "hand-space DS, eNAC in parameter space."
    )
    verdict = verdict_of(
        comparisons,
        "some starts need no learning and eNAC solves most of the others within its budget",
        "the settings in the last column explain it; our teacher grasps from above, so the plain DS can "
        "come down through V from the starts in front",
    )
    return section("chess", summary, comparisons, verdict, tables, figures, start, seed, quick)
