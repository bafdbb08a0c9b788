"""stirring (3.4.3, fig. 3.9): gamma* of stirring the fondue with the saucepan at locations A-D, the stirring
task's teacher demonstrating at A, in the thesis's gamma IK ((3.30) open loop) and ours
(:mod:`studio.lab.settings`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab.ch3_jobs import ROBOTS_CH3, smallest_sufficient_gamma, stirring_job
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import SETTINGS
from studio.lab.sweep import Job, ProgressBar, run_jobs, spawn_seeds
from studio.tasks.stirring import LOCATIONS

THESIS_GAMMA = {
    "A": ("-> 0", lambda g: g < 0.25),
    "B": ("inside (0, 1)", lambda g: 0.1 < g < 0.9),
    "C": ("-> 1", lambda g: g > 0.75),
    "D": ("inside (0, 1)", lambda g: 0.1 < g < 0.9),
}
"""gamma* of fig. 3.9 per location, and its test."""
COLUMNS = ["setting", "robot", "location", "x", "y", "z", "gamma_search", "gamma_star", "interior_minimum",
           "H", "H0_minus_H", "H_joints", "H_saucepan", "seed"]  # fmt: skip


def run_stirring(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Fig. 3.9 in both settings: H(gamma) and gamma* per robot and location."""
    start, folder = time.perf_counter(), Path(out) / "stirring"
    n_demos = 4 if quick else 6
    seeds = dict(zip(ROBOTS_CH3, spawn_seeds(seed, len(ROBOTS_CH3)), strict=True))
    todo = [
        Job(stirring_job, {"robot": robot, "location": loc, "n_demos": n_demos, "setting": name},
            seeds[robot], f"{name} {robot} {loc}")
        for name in SETTINGS
        for robot in ROBOTS_CH3
        for loc in LOCATIONS
    ]  # fmt: skip
    results = run_jobs(todo, workers=workers, scheduler=scheduler, on_progress=ProgressBar("stirring"))
    figure = new_figure(2, 2)
    axes = np.asarray(figure.axes).reshape(2, 2)
    rows, curves, v_of = [], [], {}
    for res in results:
        v = res.value
        ax = axes[list(SETTINGS).index(v["setting"]), ROBOTS_CH3.index(v["robot"])]
        g, h = np.asarray(v["curve"]).T
        ax.plot(g, h, "x-", ms=4, label=f"location {v['location']}")
        ax.set(title=f"{v['robot']}, {v['setting']} IK", xlabel="gamma", ylabel="H")
        ax.legend(fontsize=8)
        v["gamma_star"] = smallest_sufficient_gamma(v["curve"])
        v["excess"] = float(h[0] - h.min())  # H(0) - H(gamma*): what copying the gesture costs
        v_of[(v["setting"], v["robot"], v["location"])] = v
        pf, interior = v["H_per_frame"], v["interior_minimum"]
        rows.append([v["setting"], v["robot"], v["location"], *v["pan"], v["gamma"], v["gamma_star"],
                     "" if interior is None else interior, v["H"], v["excess"], pf["joints"],
                     pf["object:saucepan"], res.seed])  # fmt: skip
        curves += [[v["setting"], v["robot"], v["location"], gg, hh] for gg, hh in v["curve"]]
    tables = [
        write_csv(folder / "stirring.csv", COLUMNS, rows),
        write_csv(folder / "stirring_curves.csv", ["setting", "robot", "location", "gamma", "H"], curves),
    ]
    figures = [save_figure(figure, folder / "stirring_H_gamma.png")]

    def shown(v: dict) -> str:
        inside = "" if v["interior_minimum"] is None else f", interior minimum {v['interior_minimum']:.2f}"
        return f"{v['gamma_star']:.2f} (H {v['H']:.3f}{inside})"

    comparisons = []
    for robot in ROBOTS_CH3:
        for loc in LOCATIONS:
            text, check = THESIS_GAMMA[loc]
            here, ours = v_of[("thesis", robot, loc)], v_of[("ours", robot, loc)]
            agrees = check(here["gamma_star"])
            why = "" if agrees == check(ours["gamma_star"]) else "gamma_ik"
            comparisons.append(
                Comparison(f"{robot}: gamma* at {loc}", text, shown(ours), agrees, shown(here), why)
            )
    summary = (
        f"Stirring demonstrated {n_demos} times at A by the stirring task's teacher (the hand comes over the "
        "saucepan and circles inside its rim, `studio/tasks/stirring.py`), reproduced with the saucepan at "
        "A-D of the task (B toward the middle, C in front of the robot near the axis, D further forward and "
        "outward). As in the thesis the hand constraint is transposed with the saucepan: the frames are the "
        "joint angles and the hand relative to the saucepan, with equal alphas. gamma* is the smallest gamma "
        "within 0.03 of the lowest H (H is flat at A: the gesture alone is enough); the search's own minimum "
        "and any interior minimum of H(gamma) are in the CSV. Thesis setting: (3.30) open loop, alpha 0; "
        "ours: 20 % feedback of the hand's error and a rest-posture pull of 0.1."
    )
    verdict = verdict_of(
        comparisons,
        "gamma* goes to 0 at A, where the gesture already puts the hand in the saucepan",
        "the balance at the shifted locations depends on the demonstrations and on the IK; where the two "
        "settings disagree the last column names the IK (ours feeds back the hand's error, which makes a "
        "hump in H(gamma) near 0 and pushes the minimum to an end)",
    )
    return section("stirring", summary, comparisons, verdict, tables, figures, start, seed, quick)
