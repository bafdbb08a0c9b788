"""The chapter 4-5 experiments' sweep jobs (4.6, 4.8, 5.3, 5.5, A.2) on the simulated HOAP-3's right arm.

Models travel to the jobs as ``DSModel.to_dict()`` dicts, fitted once in the parent process on the scripted
teacher's demonstrations, as the thesis trained its GMM once (4.8.1). Each job builds its own problem from its
arguments and runs from its own seed, so it gives the same result in a process pool, on Dask or serially.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from studio.arm.ds_model import fit_ds_model
from studio.arm.posture import goal_posture
from studio.arm.reaching import REWARD_THRESHOLD, ArmReachingProblem
from studio.arm.rollout import relearning_problem
from studio.exceptions import InvalidInput
from studio.lab.ch45_problems import FirstVersionProblem, ForbiddenVolumeProblem
from studio.lab.settings import setting as named_setting
from studio.learn.improve.base import RelearningResult
from studio.learn.improve.registry import run
from studio.learn.rewards import fitness
from studio.sim.arm_collision import ArmCollision, borrowed_world
from studio.sim.robot import load_robot
from studio.sim.scene import Scene
from studio.sim.world import World
from studio.tasks import box, chess

ROBOT, ARM = "hoap3", "right"
"""The thesis's robot and arm in chapters 4-5 (4.8.1: 'the right arm of the HOAP 3 robot')."""
STOPPINGS = ("convergence", "distance", "threshold")
"""The stopping conditions of 4.5.5 as the thesis's figures name them: convergence (4.34), distance (the box
reached), threshold (R_t, 4.35, :data:`~studio.arm.reaching.REWARD_THRESHOLD`)."""
WORKSPACE = ((0.10, 0.16), (-0.32, -0.24), (0.43, 0.55))
"""The region of the 60 hand starts 'in the workspace' (4.8.1): x, y, z ranges [m], around the start line."""


def box_model(n_demos: int, seed: int) -> dict:
    """The box task's DSModel (as a dict) fitted on ``n_demos`` teacher demonstrations (no obstacle)."""
    return fit_ds_model(box.demonstrate(ROBOT, ARM, n_demos, seed)).to_dict()


def chess_model(n_demos: int, seed: int) -> dict:
    """The chess task's DSModel (as a dict), the piece as the goal."""
    return fit_ds_model(chess.demonstrate(ROBOT, ARM, n_demos, seed), goal="piece").to_dict()


def workspace_starts(count: int) -> list[list[float]]:
    """``count`` start postures whose hands lie on a 3 x 4 x 5 grid over :data:`WORKSPACE` (the first
    ``count`` in x-major order), by damped least squares from the line's middle start; a posture that
    touches the obstacle is lifted by 2 cm until it is free."""
    if not 1 <= count <= 60:
        raise InvalidInput(f"count: {count}, expected 1..60", field="count")
    arm = load_robot(ROBOT).arm(ARM)
    collision = ArmCollision(World(ROBOT, ARM, box.default_scene(ROBOT, ARM)))
    seed = box.start_line(ROBOT, ARM, 3)[1]
    (x0, x1), (y0, y1), (z0, z1) = WORKSPACE
    axes = np.linspace(x0, x1, 3), np.linspace(y0, y1, 4), np.linspace(z0, z1, 5)
    starts = []
    for x, y, z in [(x, y, z) for x in axes[0] for y in axes[1] for z in axes[2]][:count]:
        q = goal_posture(arm, np.array([x, y, z]), seed)[0]
        while collision.contact_at(q) is not None:
            z += 0.02
            q = goal_posture(arm, np.array([x, y, z]), seed)[0]
        starts.append(q.tolist())
    return starts


@contextmanager
def _problem(
    scene: Scene, model: dict, start: Sequence[float], tau: float, **options: Any
) -> Iterator[ArmReachingProblem]:
    """The job's :func:`relearning_problem` on a world and collision test lent for the ``with`` block
    (:func:`borrowed_world`): compiled once per worker process instead of once per job, the same results."""
    with borrowed_world(ROBOT, ARM, scene) as built:
        yield relearning_problem(
            ROBOT, ARM, scene, model=model, start=np.asarray(start), tau=tau, built=built, **options
        )


def _summary(result: RelearningResult) -> dict:
    return {
        "trials": len(result.history),
        "trials_to_success": result.trials_to_reached,
        "trials_to_threshold": result.trials_to_threshold,
        "trials_to_convergence": result.trials_to_convergence,
        "success": result.success,
        "reason": result.reason,
        "first_success": result.history[0].success,
        "first_fitness": fitness(result.history[0].reward),
        "final_fitness": fitness(result.best_reward),
    }


def nac_start_job(
    model: dict,
    start: Sequence[float],
    version: int,
    stopping: str,
    budget: int,
    seed: int,
    setting: str = "ours",
) -> dict:
    """eNAC from one start of the line (4.6): ``version`` 1 (4.6.1, reward 4.13 on xi^m, gamma v1) or 2
    (4.6.2, reward 4.14-4.15, gamma v2, Rprop); ``stopping`` one of :data:`STOPPINGS`; eNAC's exploration,
    tau and convergence test from the ``setting`` ("thesis" or "ours", :mod:`studio.lab.settings`)."""
    chosen = named_setting(setting)
    if stopping not in STOPPINGS:
        raise InvalidInput(f"stopping: {stopping!r}, expected one of {STOPPINGS}", field="stopping")
    settings: dict[str, Any] = dict(chosen.nac)
    if version == 1:
        settings.update(update="gradient", learning_rate=0.01)  # 4.29: the first version's plain gradient
    if stopping == "convergence":
        settings.update(chosen.nac_convergence)
    stop = {"convergence": "convergence", "distance": "reached", "threshold": "threshold"}[stopping]
    with _problem(box.default_scene(ROBOT, ARM), model, start, chosen.tau) as arm_problem:
        problem: Any = FirstVersionProblem(arm_problem) if version == 1 else arm_problem
        return _summary(run("nac", problem, budget, seed, stop=stop, threshold=REWARD_THRESHOLD, **settings))


def method_job(
    model: dict, start: Sequence[float], method: str, budget: int, seed: int, setting: str = "ours"
) -> dict:
    """One run of ``method`` from one workspace start, to its own convergence (4.8.1), in the ``setting``
    ("thesis" or "ours"): Taguchi until |f_ref(q) - f_ref(q-1)| < 0.05 (4.48) and the range has shrunk,
    eNAC until the reward slope (4.34), CMA-ES by Taguchi's F and range tolerance
    (:func:`~studio.learn.improve.cmaes.run_cmaes`); all within ``budget``. The trials to the
    first reached trial, to R_t and to convergence are counted on the way."""
    chosen = named_setting(setting)
    converge = {k: chosen.taguchi[k] for k in ("tolerance", "range_tolerance")}  # CMA-ES as Taguchi's
    options = {
        "nac": {**chosen.nac, **chosen.nac_convergence},
        "taguchi": dict(chosen.taguchi),
        "cmaes": converge,
    }
    with _problem(box.default_scene(ROBOT, ARM), model, start, chosen.tau) as problem:
        result = run(
            method, problem, budget, seed, stop="convergence", threshold=REWARD_THRESHOLD, **options[method]
        )
    return _summary(result)


def chess_job(model: dict, start: Sequence[float], budget: int, seed: int, setting: str = "ours") -> dict:
    """eNAC on the chess task from one start of the A.2 line, reward (A.1)-(A.2), stopping when the hand
    avoided V and ends on the piece; in joint space (A.1, the thesis setting) or hand space (ours)."""
    chosen = named_setting(setting)
    scene = chess.default_scene(ROBOT, ARM)
    with _problem(scene, model, start, chosen.tau, goal="piece", space=chosen.chess_space) as inner:
        problem = ForbiddenVolumeProblem(inner, scene)
        result = run("nac", problem, budget, seed, stop="reached", **chosen.nac)
        first = problem.rollout(problem.initial_parameters(), np.random.default_rng(0))
    out = _summary(result)
    out["steps_in_V_first"] = first.info["steps_in_V"]
    return out
