"""The chapter 4-5 experiments' sweep jobs (4.6, 4.8, 5.3, 5.5, A.2) on the simulated HOAP-3's right arm.

Models travel to the jobs as ``DSModel.to_dict()`` dicts, fitted once in the parent process on the scripted
teacher's demonstrations, as the thesis trained its GMM once (4.8.1). Each job builds its own problem from its
arguments and runs from its own seed, so it gives the same result in a process pool, on Dask or serially.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel, attractor_trajectory, fit_ds_model
from studio.arm.posture import goal_posture
from studio.arm.rollout import ALPHAS, LEARNED_ATTRACT, relearning_problem, reproduce_ds
from studio.arm.setup import GOAL_LIFT, GOAL_TOLERANCE, obstacle_repulsors
from studio.exceptions import InvalidInput
from studio.lab.ch45_problems import FirstVersionProblem, ForbiddenVolumeProblem
from studio.learn.dynamics import Context, ModulatedDS, Repulsor, integrate
from studio.learn.gmm import GMM
from studio.learn.improve.base import RelearningResult
from studio.learn.improve.problems import LearnedDSProblem, RepulsorProblem
from studio.learn.improve.registry import run
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS
from studio.learn.rewards import fitness
from studio.sim.arm_collision import ArmCollision
from studio.sim.robot import load_robot
from studio.sim.world import World
from studio.tasks import box, chess

ROBOT, ARM = "hoap3", "right"
"""The thesis's robot and arm in chapters 4-5 (4.8.1: 'the right arm of the HOAP 3 robot')."""
NAC_SETTINGS: dict[str, Any] = {"exploration": "parameter", "max_episodes": 30}
"""eNAC on the arm: parameter-space exploration, an update every 30 episodes at the latest."""
CONVERGENCE: dict[str, Any] = {"convergence_window": 5, "slope_tolerance": 0.5}
"""The convergence stopping condition (4.34): the slope of the last 5 noise-free rewards below 0.5 per
update."""
REWARD_THRESHOLD = -35.0
"""R_t of (4.35), set empirically like the thesis's: successful reaches score about -11 to -30 by
(4.14-4.15), blocked ones below -60."""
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


def _summary(result: RelearningResult) -> dict:
    noisefree = [t for t in result.history if not t.exploratory]
    first = next((t.index + 1 for t in noisefree if t.success), None)
    return {
        "trials": len(result.history),
        "trials_to_success": first,
        "success": result.success,
        "reason": result.reason,
        "first_success": result.history[0].success,
        "first_fitness": fitness(result.history[0].reward),
        "final_fitness": fitness(result.best_reward),
    }


def nac_start_job(
    model: dict, start: Sequence[float], version: int, stopping: str, budget: int, seed: int
) -> dict:
    """eNAC from one start of the line (4.6): ``version`` 1 (4.6.1, reward 4.13 on xi^m, gamma v1) or 2
    (4.6.2, reward 4.14-4.15, gamma v2, Rprop); ``stopping`` "convergence" (4.34), "distance" (|xi_T - xi^g|
    < d, the box reached) or "threshold" (R_t, 4.35)."""
    scene = box.default_scene(ROBOT, ARM)
    problem: Any = relearning_problem(ROBOT, ARM, scene, model=model, start=np.asarray(start))
    settings: dict[str, Any] = dict(NAC_SETTINGS)
    if version == 1:
        problem = FirstVersionProblem(problem)
        settings.update(update="gradient", learning_rate=0.01)  # 4.29: the first version's plain gradient
    if stopping == "convergence":
        settings.update(CONVERGENCE, stop_on_success=False)
    elif stopping == "threshold":
        settings.update(stop_on_success=False, reward_threshold=REWARD_THRESHOLD)
    elif stopping != "distance":
        raise InvalidInput(
            f"stopping: {stopping!r}, expected convergence, distance or threshold", field="stopping"
        )
    return _summary(run("nac", problem, budget, seed, **settings))


def method_job(model: dict, start: Sequence[float], method: str, budget: int, seed: int) -> dict:
    """One run of ``method`` from one workspace start, to its own convergence (4.8.1): Taguchi until
    |f_ref(q) - f_ref(q-1)| < 0.05 (4.48), eNAC until the reward slope (4.34), CMA-ES until pycma stops;
    all within ``budget``. The first success and the final fitness are read from the history."""
    problem = relearning_problem(
        ROBOT, ARM, box.default_scene(ROBOT, ARM), model=model, start=np.asarray(start)
    )
    settings = {**NAC_SETTINGS, **CONVERGENCE} if method == "nac" else {}
    return _summary(run(method, problem, budget, seed, stop_on_success=False, **settings))


def potential_job(model: dict, start: Sequence[float], seed: int) -> dict:
    """The potential field (5.1) from one start with the obstacle's repulsor and without it (fig. 5.4)."""
    del seed  # Deterministic.
    scene = box.default_scene(ROBOT, ARM)
    out = {}
    for label, repulsors in (("with", None), ("without", [])):
        rep = reproduce_ds(
            ROBOT,
            ARM,
            scene,
            model=model,
            start=np.asarray(start),
            method="potential-field",
            repulsors=repulsors,
        )
        out[label] = {"fitness": rep.H, "success": rep.success, "reason": rep.reason}
    return out


def _goal_point(ds_model: DSModel) -> np.ndarray:
    return (
        box.default_scene(ROBOT, ARM)["box"].position + ds_model.goal_offset + np.array([0.0, 0.0, GOAL_LIFT])
    )


def repulsor_job(model: dict, starts: Sequence[Sequence[float]], budget: int, seed: int) -> dict:
    """Taguchi learning of A_R and sigma_R for each start (5.3.2, fig. 5.7), each learned repulsor applied
    to the other starts (figs. 5.8-5.9), and the learned repulsors checked on the simulated arm."""
    ds_model, arm = DSModel.from_dict(model), load_robot(ROBOT).arm(ARM)
    goal = _goal_point(ds_model)
    default = obstacle_repulsors(box.default_scene(ROBOT, ARM))
    problems = []
    for q0 in starts:
        x0 = arm.hand_position(np.asarray(q0))
        attractor, _ = attractor_trajectory(ds_model, x0, goal)
        ds = PotentialFieldDS(attractor, weights=ALPHAS, dt=ds_model.dt)
        problems.append(
            RepulsorProblem(
                ds, x0, goal, default, amplitude_bounds=(0.0, 1.0), sigma_bounds=(0.02, 0.2), n_steps=400
            )
        )
    rng = np.random.default_rng(0)
    learned, rows = [], []
    for i, problem in enumerate(problems):
        result = run("taguchi", problem, budget, seed, stop_on_success=False)
        learned.append(result.best_params)
        initial = problem.rollout(problem.initial_parameters(), rng)
        best = problem.rollout(result.best_params, rng)
        arm_default = reproduce_ds(
            ROBOT,
            ARM,
            box.default_scene(ROBOT, ARM),
            model=model,
            start=np.asarray(starts[i]),
            method="potential-field",
        )
        arm_learned = reproduce_ds(
            ROBOT,
            ARM,
            box.default_scene(ROBOT, ARM),
            model=model,
            start=np.asarray(starts[i]),
            method="potential-field",
            repulsors=problem.repulsors(result.best_params),
        )
        rows.append(
            {
                "start": i,
                "trials": len(result.history),
                "A_R0": float(problem.initial_parameters()[0]),
                "sigma_R0": float(problem.initial_parameters()[1]),
                "A_R": float(result.best_params[0]),
                "sigma_R": float(result.best_params[1]),
                "fitness_default": fitness(initial.reward),
                "success_default": initial.success,
                "fitness_learned": fitness(best.reward),
                "success_learned": best.success,
                "arm_success_default": arm_default.success,
                "arm_success_learned": arm_learned.success,
                "path_default": initial.trajectory.tolist(),
                "path_learned": best.trajectory.tolist(),
            }
        )
    cross = [[fitness(p.rollout(params, rng).reward) for p in problems] for params in learned]
    return {"rows": rows, "cross": cross, "obstacle": default[0].centre.tolist(), "radius": default[0].radius}


def vite_demonstrations(reference: np.ndarray, n_demos: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Rows [x, x., x..] of VITE reaches (4.2, alpha 4, beta 1) to the origin from starts within 3 cm of
    ``reference`` (5.5: 'random positions around a reference point')."""
    vite = ModulatedDS(alpha=4.0, beta=1.0)
    demos = []
    for start in reference + rng.uniform(-0.03, 0.03, (n_demos, len(reference))):
        path = integrate(vite, vite.initial_state(start), Context(np.zeros(len(reference))), 400)
        acceleration = np.diff(path.velocity, axis=0) / vite.dt
        demos.append(np.column_stack([path.position[:-1], path.velocity[:-1], acceleration])[::4])
    return demos


def learned_ds_job(n_demos: int, n_starts: int, budget: int, seed: int) -> dict:
    """The learned DS (5.4-5.5): a GMM on [x, x., x..] of VITE reaches, its reproduction beside VITE's from
    new starts (fig. 5.10), and Taguchi on its output centres (+-1 m/s^2) around an obstacle put on the way
    (5.5.1, fig. 5.11)."""
    rng = np.random.default_rng(seed)
    reference = np.array([0.0, -0.15, 0.12])  # the box task's start relative to the goal [m]
    gmm = GMM(n_components=5, n_init=1, time_column=None, random_state=seed)
    learned = LearnedDS(gmm.fit(np.concatenate(vite_demonstrations(reference, n_demos, rng))))
    vite, goal = ModulatedDS(alpha=4.0, beta=1.0), np.zeros(3)
    rows = []
    for i, start in enumerate(reference + rng.uniform(-0.03, 0.03, (n_starts, 3))):
        original = integrate(vite, vite.initial_state(start), Context(goal), 400)
        plain = integrate(learned, learned.initial_state(start), Context(goal), 400)
        obstacle = Repulsor(0.5 * start, np.eye(3), 0.0, radius=0.02)  # on the straight way, half-way
        sprung = LearnedDS(learned.gmm, learned.dt, LEARNED_ATTRACT)  # as the studio's learned DS
        problem = LearnedDSProblem(sprung, start, goal, [obstacle], n_steps=600, tolerance=GOAL_TOLERANCE)
        first = problem.rollout(problem.initial_parameters(), rng)
        result = run("taguchi", problem, budget, seed, stop_on_success=False)
        best = problem.rollout(result.best_params, rng)
        rows.append(
            {
                "start": i,
                "vite_error": float(np.linalg.norm(original.position[-1])),
                "learned_error": float(np.linalg.norm(plain.position[-1])),
                "vite_time": _time_within(original.t, original.position, 0.01),
                "learned_time": _time_within(plain.t, plain.position, 0.01),
                "path_gap": float(np.max(np.linalg.norm(original.position - plain.position, axis=1))),
                "collided_first": bool(first.info["collided"]),
                "fitness_first": fitness(first.reward),
                "trials": len(result.history),
                "success": bool(best.success),
                "fitness_final": fitness(best.reward),
                "collided_final": bool(best.info["collided"]),
                "distance_final": best.info["final_distance"],
                "t": original.t.tolist(),
                "vite": original.position.tolist(),
                "learned": plain.position.tolist(),
                "vite_speed": original.velocity.tolist(),
                "learned_speed": plain.velocity.tolist(),
                "first_path": first.trajectory.tolist(),
                "best_path": best.trajectory.tolist(),
                "obstacle": obstacle.centre.tolist(),
            }
        )
    return {"rows": rows}


def _time_within(t: np.ndarray, position: np.ndarray, tolerance: float) -> float:
    inside = np.flatnonzero(np.linalg.norm(position, axis=1) < tolerance)
    return float(t[inside[0]]) if len(inside) else float("nan")


def chess_job(model: dict, start: Sequence[float], budget: int, seed: int) -> dict:
    """eNAC on the chess task from one start of the A.2 line, reward (A.1)-(A.2), stopping when the hand
    avoided V and ends on the piece."""
    scene = chess.default_scene(ROBOT, ARM)
    inner = relearning_problem(
        ROBOT, ARM, scene, model=model, start=np.asarray(start), goal="piece", space="cartesian"
    )
    problem = ForbiddenVolumeProblem(inner, scene)
    result = run("nac", problem, budget, seed, **NAC_SETTINGS)
    out = _summary(result)
    out["steps_in_V_first"] = problem.rollout(problem.initial_parameters(), np.random.default_rng(0)).info[
        "steps_in_V"
    ]
    return out
