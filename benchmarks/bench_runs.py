"""Whole relearning runs on the box task with the obstacle (thesis 4.6-4.8), each beside its floor.

- Taguchi (L54 + confirmation) to convergence (4.48 with the range test), target < 0.5 s wall;
- eNAC with the thesis's action exploration (4.12), 1,500 trials, target < 1 s.

Each run prints its wall and CPU time and trials, beside its floor: the trials it made times the per-trial
cost of the same ``mj_kinematics`` + ``mj_collision`` calls made with nothing around them (one Taguchi batch's
calls in a bare compiled loop, :mod:`bench_batch`). That floor is low for trials that reach the box: most of
that batch's rollouts stop at an early contact, a successful one sweeps all its steps near the box. The
floor with main's calls (the collision model's kinematics, main's bound test) is printed beside it. Each run
is made with the sweep's threads (:data:`~studio.sim.compiled_sweep.THREADS`) and with one. The load average
is printed: on a shared machine read the CPU times and the ratios.

Run: ``.venv/bin/python benchmarks/bench_runs.py`` (from a worktree, with ``PYTHONPATH=.``). Prints figures;
asserts nothing.
"""

from __future__ import annotations

import os
import time

import numpy as np
from bench_batch import ROWS, batch, collision_floors, cpu_ms, ds_floor, the_ds, visited

from studio.learn.improve.registry import run
from studio.sim import compiled_sweep


def timed(function) -> tuple[object, float, float]:
    """``function()``, its wall and CPU seconds."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = function()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    problem, rows = batch()
    postures, _, passes, faces = visited(problem, rows)
    made = collision_floors(problem, postures, passes)[2]
    before = collision_floors(problem, postures, faces)[0]
    ds = the_ds(problem, rows)
    floor_ds = ds_floor(
        ds, ds.initial_state(np.tile(problem.start, (ROWS, 1))), problem.goal, problem.n_steps
    )
    made(), before(), floor_ds()
    ds_ms = cpu_ms(floor_ds, 15)
    per_trial, per_trial_before = ((cpu_ms(f, 15) + ds_ms) / ROWS / 1e3 for f in (made, before))  # [s]
    runs = {
        "Taguchi to convergence": (lambda: run("taguchi", problem, 5000, 0, stop="convergence"), 0.5),
        "eNAC, action exploration (4.12), 1500 trials": (
            lambda: run("nac", problem, 1500, 0, stop="convergence", exploration="action"), 1.0),
    }  # fmt: skip
    run("taguchi", problem, 56, 0, stop="convergence")  # compile and cache
    run("nac", problem, 60, 0, stop="convergence", exploration="action")
    print(f"load average {os.getloadavg()[0]:.1f}; floor per trial {1e3 * per_trial:.3f} ms CPU (one Taguchi "
          f"batch's DS loop + the MuJoCo calls its sweep makes, bare, / {ROWS}; with main's calls "
          f"{1e3 * per_trial_before:.3f} ms)")  # fmt: skip
    threads = compiled_sweep.THREADS
    for count in sorted({threads, 1}, reverse=True):
        compiled_sweep.THREADS = count
        problem.setup.collision._compiled = None  # rebuilt on the next sweep with `count` threads
        for name, (make, target) in runs.items():
            result, wall, cpu = timed(make)
            trials = len(result.history)
            print(f"{name}, {count} sweep thread(s): {trials} trials ({result.reason}), {wall:.2f} s wall, "
                  f"{cpu:.2f} s CPU (target < {target} s wall) | floor {trials * per_trial:.2f} s CPU, "
                  f"{cpu / (trials * per_trial):.2f}x")  # fmt: skip
    compiled_sweep.THREADS = threads


if __name__ == "__main__":
    main()
