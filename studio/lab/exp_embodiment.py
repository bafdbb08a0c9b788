"""Teach on Robota II, reproduce on HOAP-3 and HOAP-2: the correspondence experiment the thesis could not run.

Robota II's right arm (4 DOF, hanging zero pose) demonstrates a reach to a cup on the table, by pure
kinematics (minimum-jerk hand paths through a via point above, damped least squares,
:func:`studio.lab.ch3_demos.follow`). Each demonstration is retargeted to the imitator
(:func:`studio.learn.correspondence.retarget`: joints by :data:`~studio.learn.correspondence.ROBOTA2_TO_HOAP`,
hand and cup rescaled about the shoulders by the ratio of the arm lengths), a task model is fitted on the
frames joints, hand and object:cup (3.18-3.21), and the task is
reproduced with the cup moved 2 cm (gamma-ik, 3.33) for every alpha on a simplex grid: the cost per frame
H_joints, H_hand, H_object (3.26) shows what each balance keeps of the teacher's gesture and of the goal.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from studio.lab.ch3_demos import follow
from studio.lab.exp_ch45 import sweep
from studio.lab.report import Comparison, Section, new_figure, save_figure, section, verdict_of, write_csv
from studio.lab.settings import OURS
from studio.learn.correspondence import ROBOTA2_TO_HOAP, arm_length_ratio, retarget
from studio.learn.reproduce import reproduce
from studio.learn.task_model import DemoArrays, fit_task_model
from studio.sim.robot import Arm, load_robot
from studio.tasks.teacher import minimum_jerk_via

TEACHER, IMITATORS = "robota2", ("hoap3", "hoap2")
FRAMES = ("joints", "hand", "object:cup")
CUP = np.array([0.16, 0.04, -0.10])
"""The cup relative to Robota II's right shoulder [m]: in front, toward the middle, below the shoulder."""
CUP_SHIFT = np.array([0.0, 0.02, 0.0])
"""How far the imitator's cup is moved from the demonstrated mean [m] (toward the middle)."""
SAMPLES = 100


def _reach(arm: Arm) -> float:
    return float(np.linalg.norm(arm.hand_position(np.zeros(arm.n)) - arm.shoulder))


def robota_demonstrations(n: int, seed: int) -> list[DemoArrays]:
    """``n`` reaches of Robota II's right hand from its rest posture to the cup, each with its own cup."""
    arm = load_robot(TEACHER).arm("right")
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, SAMPLES)
    demos = []
    for _ in range(n):
        q0 = np.clip(arm.rest + rng.normal(0.0, 0.03, arm.n), arm.lower, arm.upper)
        cup = arm.shoulder + CUP + rng.uniform(-0.015, 0.015, 3)
        p0 = arm.hand_position(q0)
        via = 0.5 * (p0 + cup) + np.array([0.0, 0.0, 0.04])
        path = minimum_jerk_via(p0, via, cup, 1.2, 2.0)(t) + rng.normal(0.0, 0.001, (SAMPLES, 3))
        q = follow(arm, q0, path, arm.lower, arm.upper)
        hand = np.array([arm.hand_position(row) for row in q])
        demos.append(
            DemoArrays(t, q, hand, {"cup": np.repeat(cup[None], SAMPLES, 0)}, np.zeros(SAMPLES), "right")
        )
    return demos


def simplex_grid(step: float) -> list[tuple[float, float, float]]:
    """(alpha_joints, alpha_hand, alpha_object) >= 0 summing to 1 on a grid of ``step`` (1/step integer)."""
    n = int(round(1.0 / step))
    return [(i / n, j / n, (n - i - j) / n) for i in range(n + 1) for j in range(n + 1 - i)]


def embodiment_job(imitator: str, n_demos: int, step: float, seed: int) -> dict:
    """Retarget Robota II's demonstrations to ``imitator``, fit once, reproduce for each alpha of the grid."""
    teacher, arm = load_robot(TEACHER).arm("right"), load_robot(imitator).arm("right")
    ratio = arm_length_ratio(_reach(teacher), _reach(arm))
    demos = [
        retarget(d, ROBOTA2_TO_HOAP, arm.lower, arm.upper, teacher.shoulder, arm.shoulder, ratio)
        for d in robota_demonstrations(n_demos, seed)
    ]
    model = fit_task_model(demos, FRAMES, n_components=4, seed=seed)
    cup = np.mean([d.objects["cup"][-1] for d in demos], axis=0) + CUP_SHIFT
    rows = []
    for alphas in simplex_grid(step):
        weighted = dataclasses.replace(model, alphas=dict(zip(FRAMES, alphas, strict=True)))
        rep = reproduce(weighted, {"right": arm}, objects={"cup": cup}, ik=OURS.gamma_ik)
        pf = rep.H_per_frame
        rows.append(
            {
                "alphas": alphas,
                "H": rep.H,
                "gamma": rep.gamma,
                "H_joints": pf["joints"],
                "H_hand": pf["hand"],
                "H_object": pf["object:cup"],
                "cup_error": float(np.linalg.norm(rep.hand_path[-1] - cup)),
            }
        )
    return {"imitator": imitator, "ratio": ratio, "rows": rows}


def run_embodiment(out: Path, quick: bool, workers: int, scheduler: str | None, seed: int) -> Section:
    """Teach on Robota II, reproduce on HOAP-3 and HOAP-2; cost per frame as the alphas vary."""
    start, folder = time.perf_counter(), Path(out) / "embodiment"
    n_demos, step = (4, 0.5) if quick else (8, 0.1)
    kwargs = [{"imitator": r, "n_demos": n_demos, "step": step} for r in IMITATORS]
    results = sweep("embodiment", embodiment_job, kwargs, list(IMITATORS), seed, workers, scheduler)
    keys = ["H", "gamma", "H_joints", "H_hand", "H_object", "cup_error"]
    rows = [
        [r.value["imitator"], *row["alphas"], *(row[k] for k in keys), r.seed]
        for r in results
        for row in r.value["rows"]
    ]
    figure = new_figure(3, len(IMITATORS), size=(3.8, 3.4))
    for i, res in enumerate(results):
        a = np.array([row["alphas"] for row in res.value["rows"]])
        for j, key in enumerate(("H_joints", "H_hand", "H_object")):
            ax = figure.axes[i * 3 + j]
            values = [row[key] for row in res.value["rows"]]
            image = ax.scatter(a[:, 0], a[:, 2], c=values, cmap="viridis", s=60)
            figure.colorbar(image, ax=ax, label=key)
            ax.set(title=f"{res.value['imitator']}: {key}", xlabel="alpha_joints", ylabel="alpha_object")
    tables = [
        write_csv(
            folder / "embodiment.csv",
            ["imitator", "alpha_joints", "alpha_hand", "alpha_object", *keys, "seed"],
            rows,
        )
    ]
    figures = [save_figure(figure, folder / "embodiment.png")]
    comparisons = []
    for res in results:
        mine = res.value["rows"]
        joints = min(mine, key=lambda r: (-r["alphas"][0], r["alphas"][2]))  # all weight on the gesture
        obj = min(mine, key=lambda r: (-r["alphas"][2], r["alphas"][0]))  # all weight on the cup
        name = res.value["imitator"]
        comparisons += [
            Comparison(
                f"{name}: the cup reached when alpha_object = 1",
                "(not run: the thesis's open question)",
                f"{obj['cup_error'] * 1000:.1f} mm (gesture only: {joints['cup_error'] * 1000:.1f} mm)",
                obj["cup_error"] <= joints["cup_error"],
            ),
            Comparison(
                f"{name}: H_joints grows as the weight leaves the gesture",
                "(not run)",
                f"{joints['H_joints']:.3f} -> {obj['H_joints']:.3f}",
                joints["H_joints"] <= obj["H_joints"],
            ),
        ]
    ratios = ", ".join(f"{r.value['ratio']:.2f}" for r in results)
    summary = (
        f"{n_demos} reaches to a cup demonstrated by Robota II's right arm (pure kinematics), retargeted "
        "to HOAP-3 "
        "and HOAP-2 (pitch = pi/2 - flexion, roll = abduction, yaw = humeral rotation, elbow negated; "
        "hand and cup "
        f"rescaled by the arm-length ratio {ratios}), one task model "
        "(K = 4) per imitator, reproduced by gamma-ik (our IK settings: the thesis ran no such experiment) "
        "with the cup moved 2 cm, for alphas on a simplex "
        "grid of "
        f"step {step}."
    )
    verdict = verdict_of(
        comparisons,
        "weighting the cup frame reaches the cup at the price of the gesture, and the "
        "gesture alone misses it: the embodiment gap shows in H_object",
        "see the CSV",
    )
    return section("embodiment", summary, comparisons, verdict, tables, figures, start, seed, quick)
