"""Relearning on the simulated arm: rollout timings and the thesis's 23 starts on a vertical line (4.6, 4.8).

Prints the time of one kinematic rollout (300 steps, 4-DOF HOAP-3 arm, MuJoCo collision test every step),
one MuJoCo-physics rollout, one Taguchi iteration (L54: 54 rows + confirmation), and then, for 23 starts on
a vertical line with box and obstacle fixed (the default box scene), the trials each method needs to its first
successful trial (stop on success, 4.5.5), mean and spread, next to the thesis's figures.

Run: ``.venv/bin/python benchmarks/bench_relearn.py [--quick] [--workers 2]``
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import mujoco
import mujoco.rollout
import numpy as np

from studio.arm.ds_model import DSModel, fit_ds_model
from studio.arm.rollout import ArmReachingProblem, relearning_problem
from studio.learn.dynamics import ModulatedDS
from studio.learn.improve.registry import run
from studio.sim.world import TIMESTEP
from studio.tasks.box import default_scene, demonstrate, start_line

ROBOT, ARM = "hoap3", "right"
NAC_SETTINGS = {"exploration": "parameter", "max_episodes": 30}
THESIS_FITNESS = {"nac": "142 (std 194)", "taguchi": "14 (std 2.7)", "cmaes": "-"}
CONVERGENCE = {"nac": {"convergence_window": 10, "slope_tolerance": 0.05}, "taguchi": {}, "cmaes": {}}
"""Settings of the runs to convergence: NAC's reward slope (4.34), Taguchi's |f_ref(q) - f_ref(q-1)| < F
(4.48), CMA-ES's own stopping rules."""
THESIS = {
    "nac": "1556 (std 1801) over 60 starts [thesis 4.8]; DS + RL 1253 over 23 starts [Guenter 2007]",
    "taguchi": "1716 (std 592) over 60 starts [thesis 4.8]",
    "cmaes": "- (not in the thesis)",
}


def _median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        function()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def timings(model: DSModel) -> None:
    """Print one rollout (kinematic, physics) and one Taguchi iteration, each beside its floor: the same
    MuJoCo calls made from a plain Python loop (kinematic), or in one ``mujoco.rollout`` call (physics)."""
    free = default_scene(ROBOT, ARM, obstacle=False)
    rng = np.random.default_rng(0)
    kinematic = relearning_problem(ROBOT, ARM, free, model=model, n_steps=300)
    physics = relearning_problem(ROBOT, ARM, free, model=model, n_steps=300, physics=True)
    theta = kinematic.initial_parameters()
    k = _median_time(lambda: kinematic.rollout(theta, rng), 20)
    k_floor = _median_time(lambda: _collision_calls(kinematic, theta), 20)
    p = _median_time(lambda: physics.rollout(theta, rng), 5)
    p_floor = _median_time(lambda: _physics_steps(physics, theta), 5)
    print(
        f"one kinematic rollout, 300 steps, collision test every step: {1e3 * k:.1f} ms (target < 2 ms) "
        f"| floor, its 300 mj_kinematics + mj_collision calls from a Python loop: {1e3 * k_floor:.1f} ms"
    )
    print(f"one MuJoCo-physics rollout, 300 steps (3 s at 500 Hz):        {1e3 * p:.1f} ms (target < 20 ms) "
          f"| floor, its 1500 mj_step in one mujoco.rollout call: {1e3 * p_floor:.1f} ms")  # fmt: skip
    blocked = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), model=model)
    taguchi = _median_time(lambda: run("taguchi", blocked, 56, 0, stop_on_success=False), 3)
    print(
        f"one Taguchi iteration (L54 + confirmation, 55 rollouts of 400 steps): {taguchi:.3f} s"
        " (target < 0.3 s; its batch beside the floor: benchmarks/bench_batch.py)"
    )


def _joint_path(problem: ArmReachingProblem, theta: np.ndarray) -> np.ndarray:
    """The joint path (S+1, n) of the DS modulated by ``theta``'s profile (no collision test)."""
    s = problem.setup
    ds = ModulatedDS(problem.policy.profile(theta)[:, None], s.model.dt, tau=problem.tau, lower=s.arm.lower,
                     upper=s.arm.upper)  # fmt: skip
    return ds.run(ds.initial_state(problem.start[None]), problem.goal, problem.n_steps).position[:, 0]


def _collision_calls(problem: ArmReachingProblem, theta: np.ndarray) -> None:
    """The rollout's postures through mj_kinematics + mj_collision, one by one from Python."""
    c = problem.setup.collision
    m, d, index = c.model, c.data, c._qslice
    for q in _joint_path(problem, theta)[1:]:
        d.qpos[index] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)


def _physics_steps(problem: ArmReachingProblem, theta: np.ndarray) -> None:
    """The physics steps of the played rollout in one mujoco.rollout call: the same controls (the joint path
    interpolated at 500 Hz, as :meth:`World.playback` makes them), without reading anything back."""
    world, dt = problem.setup.world, problem.setup.model.dt
    q = _joint_path(problem, theta)
    world.set_joint_positions(q[0])
    m, d = world.model, world.data
    times = np.arange(len(q)) * dt
    taus = np.arange(1, round(times[-1] / TIMESTEP) + 1) * TIMESTEP
    ctrl = np.tile(d.ctrl, (len(taus), 1))
    ctrl[:, world._actuator] = np.column_stack([np.interp(taus, times, column) for column in q.T])
    state = np.empty((1, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_getState(m, d, state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.rollout.rollout(m, d, state, ctrl[None])


def trials_at(job: tuple) -> tuple[int, str, int, int, bool, float]:
    """Trials of one method from one start: to the first success, or to convergence; and the fitness |r|
    of the best trial."""
    index, start, model_dict, method, seed, budget, converge = job
    problem = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), start=start, model=model_dict)
    settings = {**(NAC_SETTINGS if method == "nac" else {}), **(CONVERGENCE[method] if converge else {})}
    result = run(method, problem, budget, seed, stop_on_success=not converge, **settings)
    return index, method, seed, len(result.history), result.success, abs(result.best_reward)


def _run_all(
    starts: list[np.ndarray], model: DSModel, seeds: int, budget: int, converge: bool, workers: int
) -> list[tuple[int, str, int, int, bool, float]]:
    """:func:`trials_at` for every start, NAC and CMA-ES with ``seeds`` seeds each, Taguchi once."""
    model_dict = model.to_dict()
    jobs = [
        (i, q, model_dict, method, seed, budget, converge)
        for i, q in enumerate(starts)
        for method, n_seeds in (("nac", seeds), ("taguchi", 1), ("cmaes", seeds))
        for seed in range(n_seeds)
    ]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(trials_at, jobs))


def convergence(model: DSModel, budget: int, seeds: int, every: int, workers: int) -> None:
    """Runs to convergence from every ``every``-th start: trials and final fitness, as the thesis reports."""
    starts = start_line(ROBOT, ARM, 23)[::every]
    results = _run_all(starts, model, seeds, budget, True, workers)
    print(f"\nruns to convergence from {len(starts)} of the 23 starts, budget {budget} (stop_on_success off)")
    for method in ("nac", "taguchi", "cmaes"):
        rows = [r for r in results if r[1] == method]
        trials = np.array([r[3] for r in rows])
        fit = np.array([r[5] for r in rows])
        ok = sum(r[4] for r in rows)
        print(
            f"{method:8s} trials mean {trials.mean():7.1f} (std {trials.std():6.1f}), final fitness mean "
            f"{fit.mean():6.1f} (std {fit.std():5.1f}), successful {ok}/{len(rows)} runs | thesis: trials "
            f"{THESIS[method].split(' over')[0]}, fitness {THESIS_FITNESS[method]}"
        )


def experiment(model: DSModel, budget: int, seeds: int, workers: int) -> None:
    """The 23 starts on a vertical line: trials to success per method."""
    results = _run_all(start_line(ROBOT, ARM, 23), model, seeds, budget, False, workers)
    table: dict[str, np.ndarray] = {}
    solved: dict[str, np.ndarray] = {}
    for method in ("nac", "taguchi", "cmaes"):
        rows = [r for r in results if r[1] == method]
        n_seeds = 1 + max(r[2] for r in rows)
        table[method] = np.zeros((23, n_seeds))
        solved[method] = np.zeros((23, n_seeds), bool)
        for i, _, seed, trials, success, _ in rows:
            table[method][i, seed], solved[method][i, seed] = trials, success
    print(f"\ntrials to the first success, per start (1 = the plain DS already succeeds), budget {budget}")
    print("start  z [m]   NAC (mean of seeds)   Taguchi   CMA-ES (mean of seeds)")
    heights = np.linspace(0.40, 0.52, 23)
    for i in range(23):
        print(
            f"{i + 1:5d}  {heights[i]:.3f}   {table['nac'][i].mean():10.1f}"
            f"{'*' if not solved['nac'][i].all() else ' '}          {table['taguchi'][i, 0]:5.0f}"
            f"{'*' if not solved['taguchi'][i].all() else ' '}    {table['cmaes'][i].mean():10.1f}"
            f"{'*' if not solved['cmaes'][i].all() else ' '}"
        )
    print("(* = at least one run used the whole budget without success)\n")
    blocked = table["taguchi"][:, 0] > 1
    print(f"starts where the plain DS is blocked: {int(blocked.sum())} of 23")
    for method in ("nac", "taguchi", "cmaes"):
        runs, ok = table[method], solved[method]
        hard = runs[blocked]
        print(
            f"{method:8s} all starts: mean {runs.mean():7.1f} (std {runs.std():7.1f}) trials, solved "
            f"{ok.sum()}/{ok.size} runs; blocked starts only: mean {hard.mean():7.1f} (std {hard.std():7.1f})"
            f" | thesis: {THESIS[method]}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="6 demos, budgets 200/300, 2 seeds, 3 starts run to convergence",
    )
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    wall = time.perf_counter()
    demos = demonstrate(ROBOT, ARM, 6 if args.quick else 26, 1)
    fitted = time.perf_counter()
    model = fit_ds_model(demos)
    print(
        f"{len(demos)} scripted demonstrations: {fitted - wall:.1f} s; the DS model (GMM fits, EM on one BLAS"
        f" thread): {time.perf_counter() - fitted:.2f} s"
    )
    timings(model)
    experiment(model, 200 if args.quick else 1000, 2 if args.quick else 5, args.workers)
    if args.quick:
        convergence(model, 300, 1, 11, args.workers)
    else:
        convergence(model, 1000, 2, 4, args.workers)
    print(f"\nwall time: {time.perf_counter() - wall:.0f} s on {args.workers} workers")


if __name__ == "__main__":
    main()
