"""Relearning benchmark

Times a kinematic 300-step DS integration and one extended-Taguchi iteration (L54: 54 rows + 1 confirmation
run) on the 2-D toy reaching problem, then counts trials to success for eNAC, Taguchi and CMA-ES from starts
on a vertical line (as the thesis's 23 starts, 4.6), with the thesis's figures beside them.
"""

import argparse
import time

import numpy as np

from studio.learn.dynamics import Context, ModulatedDS, integrate
from studio.learn.improve.policy import toy_reaching_problem
from studio.learn.improve.registry import run

THESIS = "thesis (box task, HOAP-3, 60 starts): NAC 1556 +- 1801 trials, Taguchi 1716 +- 592"


def _best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main(starts: int = 7, seeds: int = 3, budget: int = 3000) -> None:
    rng = np.random.default_rng(0)
    for dim in (2, 4):
        ds = ModulatedDS(rng.normal(size=(100, dim)))
        state, context = ds.initial_state(np.zeros(dim)), Context(np.ones(dim))
        seconds = _best_of(lambda ds=ds, state=state, context=context: integrate(ds, state, context, 300), 20)
        print(f"DS integration, 300 steps, {dim}-D: {1e3 * seconds:.2f} ms")

    problem = toy_reaching_problem()
    seconds = _best_of(lambda: run("taguchi", problem, 56, 0, stop_on_success=False, array="L54"), 5)
    print(f"one Taguchi iteration on the toy (55 rollouts of 300 steps, batched): {1e3 * seconds:.1f} ms")
    seconds = _best_of(lambda: problem.rollout(problem.initial_parameters(), rng), 20)
    print(f"one toy rollout (300 steps, unbatched): {1e3 * seconds:.2f} ms")

    print(f"\ntrials to success, {starts} starts on x = 0, y in [-0.2, 0.2], budget {budget}; {THESIS}")
    for criterion, options in (
        ("first success (|xi_T - xi^g| < d, no collision)", {}),
        ("reward > -10 (4.35)", {"stop_on_success": False, "reward_threshold": -10.0}),
    ):
        print(f"  stopping rule: {criterion}")
        for method in ("nac", "taguchi", "cmaes"):
            counts, failures, start_time = [], 0, time.perf_counter()
            for y in np.linspace(-0.2, 0.2, starts):
                start_problem = toy_reaching_problem(start=(0.0, float(y)))
                for seed in range(1, (1 if method == "taguchi" else seeds) + 1):  # Taguchi is deterministic
                    result = run(method, start_problem, budget, seed, **options)
                    counts.append(len(result.history))
                    failures += not result.success
            wall = time.perf_counter() - start_time
            print(
                f"    {method:8s} mean {np.mean(counts):7.1f}  std {np.std(counts):7.1f}  "
                f"max {np.max(counts):5d}  failures {failures}/{len(counts)}  wall {wall:.1f} s"
            )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=7)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--budget", type=int, default=3000)
    main(**vars(parser.parse_args()))
