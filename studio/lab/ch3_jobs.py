"""The chapter-3 experiments' sweep jobs (3.4.1, 3.4.3, 3.4.5), on HOAP-2 (the thesis's robot) and HOAP-3.

Each job makes its own demonstrations, with the task's teacher (:mod:`studio.tasks`; reaching: the dots
teacher reaching from the body's middle), and fits its own task model from its seed, so it gives the same
result in a process pool, on a Dask cluster or serially.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from studio.lab.ch3_demos import anatomical
from studio.lab.settings import setting as named_setting
from studio.learn.reproduce import Reproduction, reproduce
from studio.learn.task_model import TaskModel, fit_task_model
from studio.sim.robot import load_robot
from studio.tasks import bucket, chess, dots, stirring, sugar

ROBOTS_CH3 = ("hoap2", "hoap3")
"""The chapter-3 experiments run on HOAP-2, the thesis's robot there, and on HOAP-3."""
CARRY_TASKS = ("chess", "sugar", "bucket")
REACH_ALPHAS = (1 / 7, 2 / 7, 4 / 7)
"""alpha_1..3 of the reaching experiment (3.4.3, 1st experiment): the dot counts twice the hand path."""


def _curve(rep: Reproduction) -> list[tuple[float, float]]:
    """The (gamma, H) points the gamma search evaluated (the crosses of figs. 3.7-3.9)."""
    s = rep.search
    return [(float(g), float(h)) for g, h in zip(s.explored_gamma, s.explored_cost, strict=True)]


def smallest_sufficient_gamma(curve: Sequence[tuple[float, float]], tolerance: float = 0.03) -> float:
    """The smallest gamma whose H is within ``tolerance`` of the lowest H explored.

    Where H(gamma) is flat, every balance reproduces the task as well, and the gesture alone is enough (3.4.3,
    location A): this reads gamma* there as 0 rather than as wherever the search happened to stop.
    """
    g, h = np.asarray(curve, float).T
    return float(g[h <= h.min() + tolerance].min())


def reaching_job(robot: str, dot: bool, n_demos: int, seed: int, setting: str = "ours") -> dict:
    """H(gamma) of the right arm (the contralateral gesture as shown) and of the left arm (ipsilateral), by
    the ``setting``'s gamma IK, on the dots teacher's contralateral reaches from the body's middle
    (:func:`studio.tasks.dots.demonstrate`, as the thesis's demonstrator reached), the dot (if ``dot``) at
    the thesis's place beyond the right arm's reach (:func:`studio.tasks.dots.default_scene`)."""
    ik = named_setting(setting).gamma_ik
    r = load_robot(robot)
    demos = dots.demonstrate(robot, "right", n_demos, seed, dots=dot, start="middle")
    target = dots.default_scene(robot, "right")["dot"].position
    objects = {"dot": target} if dot else {}
    out: dict = {"robot": robot, "dot": dot, "setting": setting, "target": target.tolist(), "arms": {}}
    for side, arm_demos in (("right", demos), ("left", anatomical(demos))):
        model = fit_task_model(arm_demos, alphas=REACH_ALPHAS, n_components=4, seed=seed)
        rep = reproduce(model, {side: r.arm(side)}, objects=objects, ik=ik)
        out["arms"][side] = {
            "H": rep.H,
            "gamma": rep.gamma,
            "gamma_star": smallest_sufficient_gamma(_curve(rep)),
            "H_per_frame": rep.H_per_frame,
            "end": rep.hand_path[-1].tolist(),
            "curve": _curve(rep),
        }
    out["chosen"] = min(out["arms"], key=lambda side: out["arms"][side]["H"])
    return out


def stirring_job(robot: str, location: str, n_demos: int, seed: int, setting: str = "ours") -> dict:
    """gamma* and H(gamma) of the right arm stirring with the saucepan at ``location`` (fig. 3.9): the
    stirring task's teacher demonstrates at A (:func:`studio.tasks.stirring.demonstrate`), the gamma IK is
    the ``setting``'s ((3.30) open loop in "thesis", ours in "ours")."""
    frames = ("joints", "object:saucepan")  # the hand-position constraint moves with the saucepan (3.4.3)
    demos = stirring.demonstrate(robot, "right", n_demos, seed)
    model = fit_task_model(demos, frames, 8, {f: 0.5 for f in frames}, seed)
    pan = stirring.default_scene(robot, "right", location=location)["saucepan"].position
    ik = named_setting(setting).gamma_ik
    rep = reproduce(model, {"right": load_robot(robot).arm("right")}, objects={"saucepan": pan}, ik=ik)
    interior = [float(m) for m in rep.search.minima if 0.1 < m < 0.9]
    return {
        "robot": robot,
        "location": location,
        "setting": setting,
        "pan": pan.tolist(),
        "gamma": rep.gamma,
        "H": rep.H,
        "H_per_frame": rep.H_per_frame,
        "interior_minimum": interior[0] if interior else None,
        "curve": _curve(rep),
    }


CARRIED = {"chess": "piece", "sugar": "sugar", "bucket": "bucket"}
"""The object each carry task's teacher records and its cost map moves."""


def carry_models(robot: str, task: str, n_demos: int, seed: int) -> tuple[dict[str, TaskModel], np.ndarray]:
    """The task's models fitted on its teacher's demonstrations (:mod:`studio.tasks`), one frame per the
    carried object (the chess piece's V and the bucket's handles move with it), and where the object was
    demonstrated on average (3,): chess, the right arm's; sugar and bucket, each arm's own."""
    teacher = {"chess": chess.demonstrate, "sugar": sugar.demonstrate, "bucket": bucket.demonstrate}[task]
    frames = ("joints", "hand", f"object:{CARRIED[task]}")
    sides = ("right",) if task == "chess" else ("right", "left")
    demos = {side: teacher(robot, side, n_demos, seed) for side in sides}
    models = {side: fit_task_model(d, frames, n_components=5, seed=seed) for side, d in demos.items()}
    shown = np.mean([d.objects[CARRIED[task]][0] for d in demos["right"]], axis=0)
    return models, shown


def cost_map_job(
    robot: str, task: str, xs: Sequence[float], ys: Sequence[float], n_demos: int, seed: int
) -> dict:
    """H of the best reproduction (constraint-based IK, 3.47) for the object at every (x, y) of the grid.

    chess: one model of the right arm, reproduced by either arm (mirrored for the left); sugar: one model per
    arm from its own demonstrations, the lower H chosen; bucket: both arms at once, H their mean.
    """
    r = load_robot(robot)
    models, shown = carry_models(robot, task, n_demos, seed)
    rows = []
    for x in xs:
        for y in ys:
            objects = {CARRIED[task]: np.array([x, y, shown[2]])}
            if task == "chess":
                per_arm = reproduce(
                    models["right"], r.arms, objects=objects, method="constraint-ik"
                ).per_arm_H
            else:
                per_arm = {
                    side: reproduce(m, {side: r.arm(side)}, objects=objects, method="constraint-ik").H
                    for side, m in models.items()
                }
            best = min(per_arm, key=per_arm.get)
            h = float(np.mean(list(per_arm.values()))) if task == "bucket" else per_arm[best]
            rows.append(
                {
                    "x": float(x),
                    "y": float(y),
                    "H_right": per_arm["right"],
                    "H_left": per_arm["left"],
                    "H": h,
                    "arm": best,
                }
            )
    return {"robot": robot, "task": task, "rows": rows, "demonstrated": shown.tolist()}


def y_switch(ys: Sequence[float], h_right: Sequence[float], h_left: Sequence[float]) -> float | None:
    """Where along y the lower-H arm changes from right to left (linear interpolation), or None."""
    d = np.asarray(h_left, float) - np.asarray(h_right, float)  # > 0 where the right arm is better
    ys = np.asarray(ys, float)
    for i in range(len(d) - 1):
        if d[i] > 0 >= d[i + 1] or d[i] >= 0 > d[i + 1]:
            return float(ys[i] + (ys[i + 1] - ys[i]) * d[i] / (d[i] - d[i + 1]))
    return None


def map_grid(robot: str, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Object positions of the cost maps: x from 0.35 to 0.75 reach in front of the shoulder, |y| within
    1.2 shoulder half-widths."""
    arm = load_robot(robot).arm("right")
    reach = float(np.linalg.norm(arm.hand_position(np.zeros(arm.n)) - arm.shoulder))
    half = float(abs(arm.shoulder[1]))
    xs = arm.shoulder[0] + reach * np.linspace(0.35, 0.75, nx)
    return xs, np.linspace(-1.2 * half, 1.2 * half, ny)
