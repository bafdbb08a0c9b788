"""The chapter-3 experiments: H(gamma) with and without the dot (figs. 3.7-3.8) and the cost maps of chess,
sugar and bucket (figs. 3.17, 3.20, 3.23); gamma* at the stirring locations A-D (fig. 3.9) is in
:mod:`studio.lab.exp_stirring`.

Each ``run_*`` builds its sweep of :mod:`studio.lab.ch3_jobs`, runs it, writes CSV tables and a PNG under
``out / name`` and returns its :class:`~studio.lab.report.Section` with the thesis's result beside ours.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from studio.lab.ch3_jobs import (
    CARRY_TASKS,
    ROBOTS_CH3,
    cost_map_job,
    map_grid,
    reaching_job,
    y_switch,
)
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import SETTINGS
from studio.lab.sweep import Job, JobResult, ProgressBar, run_jobs, spawn_seeds


def _sweep(jobs: list[Job], workers: int, scheduler: str | None, label: str) -> list[JobResult]:
    return run_jobs(jobs, workers=workers, scheduler=scheduler, on_progress=ProgressBar(label))


REACHING_COLUMNS = ["setting", "robot", "dot", "arm", "H", "gamma_search", "gamma_star", "chosen", "H_joints",
                    "H_hand", "H_dot", "seed"]  # fmt: skip
REACHING_THESIS = {
    "arm chosen with the dot": "left (ipsilateral substitution)",
    "gamma* of the ipsilateral reach": "toward the hand path",
    "arm chosen without the dot": "right (the gesture copied)",
    "gamma* of the contralateral reach without the dot": "toward the joint angles (the gesture copied)",
}
"""The thesis's result for each quantity of reaching-dot (figs. 3.7-3.8)."""


def run_reaching_dot(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 3.7-3.8 in both settings: H(gamma) of each arm for a contralateral reach, with and without the
    target dot, by the thesis's gamma IK ((3.30) open loop) and ours."""
    start = time.perf_counter()
    folder = Path(out) / "reaching-dot"
    n_demos = 8 if quick else 12
    seeds = dict(zip(ROBOTS_CH3, spawn_seeds(seed, len(ROBOTS_CH3)), strict=True))
    jobs = [
        Job(reaching_job, {"robot": robot, "dot": dot, "n_demos": n_demos, "setting": name}, seeds[robot],
            f"{name} {robot} dot={dot}")
        for name in SETTINGS
        for robot in ROBOTS_CH3
        for dot in (True, False)
    ]  # fmt: skip
    results = _sweep(jobs, workers, scheduler, "reaching-dot")
    rows, curves = [], []
    figure = new_figure(4, 2)
    for ax, res in zip(figure.axes, results, strict=True):
        v = res.value
        for side, arm in v["arms"].items():
            pf = arm["H_per_frame"]
            rows.append([v["setting"], v["robot"], v["dot"], side, arm["H"], arm["gamma"], arm["gamma_star"],
                         v["chosen"] == side, pf.get("joints", 0.0), pf.get("hand", 0.0),
                         pf.get("object:dot", float("nan")), res.seed])  # fmt: skip
            curves += [[v["setting"], v["robot"], v["dot"], side, g, h] for g, h in arm["curve"]]
            g, h = np.asarray(arm["curve"]).T
            ax.plot(g, h, "x-", ms=4, label=f"{side} arm ({'ipsi' if side == 'left' else 'contra'}lateral)")
            ax.plot([arm["gamma"]], [arm["H"]], "o", color=ax.lines[-1].get_color())
        title = f"{v['robot']}, {'with' if v['dot'] else 'without'} the dot, {v['setting']} IK"
        ax.set(title=title, xlabel="gamma", ylabel="H")
        ax.legend(fontsize=7)
    tables = [
        write_csv(folder / "reaching.csv", REACHING_COLUMNS, rows),
        write_csv(folder / "reaching_curves.csv", ["setting", "robot", "dot", "arm", "gamma", "H"], curves),
    ]
    figures = [save_figure(figure, folder / "reaching_H_gamma.png")]
    by = {(r.value["setting"], r.value["robot"], r.value["dot"]): r.value for r in results}
    comparisons = []
    for robot in ROBOTS_CH3:
        here, ours = (_reaching_measures(by[(n, robot, True)], by[(n, robot, False)]) for n in SETTINGS)
        for quantity, text in REACHING_THESIS.items():
            (h_text, h_ok), (o_text, o_ok) = here[quantity], ours[quantity]
            why = "gamma_ik" if h_ok != o_ok else ("" if h_ok else "demonstrations")
            comparisons.append(Comparison(f"{robot}: {quantity}", text, o_text, h_ok, h_text, why))
    summary = (
        f"A right-hand reach from the middle of the body to the left side ({n_demos} demonstrations per "
        "condition by the dots teacher, each from the body's middle to a dot just inside the arm's "
        "crossing limit), reproduced with the dot at the thesis's place (13 cm ahead, 10 cm left, beyond "
        "the right arm's reach) and without it (the same reaches, no object). alpha = (1/7, 2/7, 4/7) as "
        "in the thesis (without the dot the object term is "
        "missing and the others are rescaled). The right arm reproduces the demonstrated (contralateral) "
        "gesture; the left arm keeps the Cartesian goals and maps the joint angles anatomically (roll and "
        "yaw change sign). gamma-ik (3.33) with the search of (3.34)-(3.40), by (3.30) open loop (thesis "
        "settings) and by ours (20 % feedback, rest pull 0.1); crosses are the points the search "
        "evaluated. gamma* is the smallest gamma within 0.03 of the lowest H (the search's own minimum is "
        "in the CSV)."
    )
    verdict = verdict_of(
        comparisons,
        "the dot makes the left arm's ipsilateral reach cheaper, as in the thesis",
        "the last column names the IK where the two settings disagree, and the demonstrations where both "
        "do: on the teacher's reaches, which cross the axis by 1-5 cm only (the thesis's human reached "
        "further), the left arm's H(gamma) is lowest at or within 0.03 of gamma 0, so gamma* reads 0",
    )
    return section("reaching-dot", summary, comparisons, verdict, tables, figures, start, seed, quick)


def _reaching_measures(with_dot: dict, without: dict) -> dict[str, tuple[str, bool]]:
    """Each quantity of :data:`REACHING_THESIS` for one setting: what we show and whether it matches."""
    g, g_right = with_dot["arms"]["left"]["gamma_star"], without["arms"]["right"]["gamma_star"]

    def chosen(v: dict) -> str:
        return f"{v['chosen']} (H right {v['arms']['right']['H']:.3f}, left {v['arms']['left']['H']:.3f})"

    return dict(
        zip(
            REACHING_THESIS,
            [
                (chosen(with_dot), with_dot["chosen"] == "left"),
                (f"{g:.2f}", g > 0.5),
                (chosen(without), without["chosen"] == "right"),
                (f"{g_right:.2f}", g_right < 0.5),
            ],
            strict=True,
        )
    )


def run_cost_maps(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Figs. 3.17, 3.20, 3.23: H of the best reproduction over object positions, and the arm chosen."""
    start = time.perf_counter()
    folder = Path(out) / "cost-maps"
    n_demos, (nx, ny) = (5, (3, 5)) if quick else (8, (9, 17))
    seeds = dict(zip(ROBOTS_CH3, spawn_seeds(seed, len(ROBOTS_CH3)), strict=True))
    grids = {robot: map_grid(robot, nx, ny) for robot in ROBOTS_CH3}
    jobs = [
        Job(
            cost_map_job,
            {
                "robot": robot,
                "task": task,
                "xs": grids[robot][0].tolist(),
                "ys": grids[robot][1].tolist(),
                "n_demos": n_demos,
            },
            seeds[robot],
            f"{robot} {task}",
        )
        for robot in ROBOTS_CH3
        for task in CARRY_TASKS
    ]
    results = _sweep(jobs, workers, scheduler, "cost-maps")
    rows, switches = [], []
    figure = new_figure(len(CARRY_TASKS), len(ROBOTS_CH3), size=(4.0, 3.4))
    for i, robot in enumerate(ROBOTS_CH3):
        xs, ys = grids[robot]
        for j, task in enumerate(CARRY_TASKS):
            res = next(r for r in results if r.value["robot"] == robot and r.value["task"] == task)
            grid = [res.value["rows"][k * len(ys) : (k + 1) * len(ys)] for k in range(len(xs))]  # (nx, ny)
            h = np.array([[row["H"] for row in line] for line in grid])
            left = np.array([[row["arm"] == "left" for row in line] for line in grid])
            rows += [
                [
                    robot,
                    task,
                    row["x"],
                    row["y"],
                    row["H_right"],
                    row["H_left"],
                    row["H"],
                    row["arm"],
                    res.seed,
                ]
                for row in res.value["rows"]
            ]
            for x, line in zip(xs, grid, strict=True):
                s = y_switch(ys, [row["H_right"] for row in line], [row["H_left"] for row in line])
                switches.append([robot, task, float(x), float("nan") if s is None else s])
            ax = figure.axes[i * len(CARRY_TASKS) + j]
            image = ax.pcolormesh(
                ys, xs, h, shading="nearest", cmap="viridis", vmin=0, vmax=max(0.5, h.max())
            )
            if task != "bucket":
                ax.contour(ys, xs, left.astype(float), levels=[0.5], colors="w", linewidths=1.5)
            ax.set(title=f"{robot} {task}", xlabel="y [m]", ylabel="x [m]")
            figure.colorbar(image, ax=ax, label="H")
    tables = [
        write_csv(
            folder / "cost_maps.csv",
            ["robot", "task", "x", "y", "H_right", "H_left", "H", "arm", "seed"],
            rows,
        ),
        write_csv(folder / "switch.csv", ["robot", "task", "x", "y_switch"], switches),
    ]
    figures = [save_figure(figure, folder / "cost_maps.png")]
    comparisons = []
    for robot in ROBOTS_CH3:
        ys = grids[robot][1]
        sugar = [s[3] for s in switches if s[0] == robot and s[1] == "sugar" and np.isfinite(s[3])]
        mean_switch = float(np.mean(sugar)) if sugar else float("nan")
        extent = float(ys[-1] - ys[0])
        comparisons.append(
            Comparison(
                f"{robot}: sugar, y where the left arm takes over",
                "x_1 = 0 (the symmetry axis)",
                f"{mean_switch * 1000:.1f} mm (grid {extent * 1000:.0f} mm wide)",
                bool(sugar) and abs(mean_switch) < 0.1 * extent,
            )
        )
        chess = [r for r in rows if r[0] == robot and r[1] == "chess"]
        best = min(chess, key=lambda r: r[6])
        layout = next(r.value for r in results if r.value["robot"] == robot and r.value["task"] == "chess")
        layout = layout["demonstrated"]
        comparisons.append(
            Comparison(
                f"{robot}: chess, lowest H",
                "piece in front of the right arm",
                f"H {best[6]:.3f} at ({best[2]:.3f}, {best[3]:.3f}) m, demonstrated at "
                f"({layout[0]:.3f}, {layout[1]:.3f})",
                best[7] == "right" and best[3] < 0,
            )
        )
        bucket = [r for r in rows if r[0] == robot and r[1] == "bucket"]
        best = min(bucket, key=lambda r: r[6])
        comparisons.append(
            Comparison(
                f"{robot}: bucket, lowest H",
                "bucket near the demonstrated place (in the middle)",
                f"H {best[6]:.3f} at ({best[2]:.3f}, {best[3]:.3f}) m",
                abs(best[3]) <= 0.25 * extent,
            )
        )
    summary = (
        f"Pick-and-carry tasks demonstrated {n_demos} times each by the task teachers "
        "(`studio/tasks/chess.py`, `sugar.py`, `bucket.py`; no torso DOF): chess (the right hand grasps the "
        "piece on its side from above, clear of the forbidden volume; one model, reproduced by either arm, "
        "mirrored for the left), sugar (taught separately with the right hand on the right half of a box in "
        "the middle and with the left hand on its left half, brought to the mouth; one model per arm, the "
        "lower H chosen), bucket (both hands at the handles, H the mean of the two arms). Each model has "
        "the frames joints, hand and the carried object (the piece's volume and the bucket's handles move "
        f"with it). Object positions on a {nx} x {ny} grid; constraint-based IK (3.47); the white line is "
        "where the left arm's H becomes the lower."
    )
    verdict = verdict_of(
        comparisons,
        "the sugar task switches arms on the symmetry axis and each map is lowest "
        "near where its object was demonstrated",
        "see the CSV for the maps",
    )
    return section("cost-maps", summary, comparisons, verdict, tables, figures, start, seed, quick)
