"""The chapter-5 experiments' sweep jobs (5.3, 5.5) on the box task: the potential field, the learned
repulsor and the learned DS, each from its own arguments and seed (so the same in a pool, on Dask or
serially).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from studio.arm.ds_model import DSModel, attractor_trajectory
from studio.arm.rollout import ALPHAS, reproduce_ds
from studio.arm.setup import GOAL_LIFT, GOAL_TOLERANCE, obstacle_repulsors
from studio.lab.ch45_jobs import ARM, ROBOT
from studio.lab.settings import setting as named_setting
from studio.learn.dynamics import Context, ModulatedDS, Repulsor, integrate
from studio.learn.gmm import GMM
from studio.learn.improve.problems import LearnedDSProblem, RepulsorProblem
from studio.learn.improve.registry import run
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS
from studio.learn.rewards import fitness
from studio.sim.robot import load_robot
from studio.tasks import box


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
        result = run("taguchi", problem, budget, seed, stop="convergence")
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


def learned_ds_job(n_demos: int, n_starts: int, budget: int, seed: int, setting: str = "ours") -> dict:
    """The learned DS (5.4-5.5): a GMM on [x, x., x..] of VITE reaches, its reproduction beside VITE's from
    new starts (fig. 5.10), and Taguchi on its output centres (+-1 m/s^2) around an obstacle put on the way
    (5.5.1, fig. 5.11); the spring to the goal from the ``setting`` (the thesis's DS has none)."""
    chosen = named_setting(setting)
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
        sprung = LearnedDS(learned.gmm, learned.dt, chosen.learned_spring)
        problem = LearnedDSProblem(sprung, start, goal, [obstacle], n_steps=600, tolerance=GOAL_TOLERANCE)
        first = problem.rollout(problem.initial_parameters(), rng)
        result = run(
            "taguchi",
            problem,
            budget,
            seed,
            stop="convergence",
            **{k: v for k, v in chosen.taguchi.items() if k != "array"},
        )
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
