"""Timings of the encoding (chapter 3): GMM fit with K chosen by BIC, GMR against the PyPI gmr package, DTW
beside its floor.

Run: ``.venv/bin/python benchmarks/bench_learn.py``. Prints figures; asserts nothing.
"""

import time
from collections.abc import Callable

import numpy as np
from gmr import GMM as PyPIGMM

from studio.learn.align import _kernels, dtw_distance
from studio.learn.gmm import GMM
from studio.learn.gmr import condition, gmr


def best_of(function: Callable[[], object], repeat: int, number: int = 1) -> float:
    """Best time of `repeat` runs of `number` calls, per call [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        times.append((time.perf_counter() - start) / number)
    return min(times)


def synthetic_demonstrations(
    n_demos: int = 26, T: int = 100, seed: int = 0
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Smooth 4-joint trajectories [rad] over 1 s with per-demo amplitude, phase and offset, plus noise."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, T)
    trajectories = []
    for _ in range(n_demos):
        amplitude = 0.5 * (1 + rng.normal(0, 0.1, 4))
        phase = rng.normal(0, 0.1, 4)
        offset = rng.normal(0, 0.05, 4)
        joints = offset + amplitude * np.sin(np.pi * np.outer(t, [1.0, 1.5, 2.0, 0.5]) + phase)
        trajectories.append(joints + rng.normal(0, 0.01, joints.shape))
    return t, trajectories


def main() -> None:
    t, trajectories = synthetic_demonstrations()
    model = GMM("auto", max_components=10).fit_demonstrations(t, trajectories)
    fit_s = best_of(lambda: GMM("auto", max_components=10).fit_demonstrations(t, trajectories), repeat=3)
    print(
        f"(a) GMM fit, 26 demos x 100 samples x 5 dims, K by BIC over 1..10: {fit_s * 1e3:.0f} ms "
        f"(target < 1000 ms); K = {model.n_components_}, converged = {model.converged_}"
    )

    queries = np.linspace(0.0, 1.0, 100)
    conditional = condition(model, [0], [1, 2, 3, 4])
    reference = PyPIGMM(model.n_components_, model.priors_, model.means_, model.covariances_)
    same = np.allclose(conditional.predict(queries).mean, reference.predict(np.array([0]), queries[:, None]))
    for _ in range(3):  # Interleave to share any load on the machine fairly.
        ours = best_of(lambda: conditional.predict(queries), repeat=5, number=200)
        ours_full = best_of(lambda: gmr(model, queries, [0], [1, 2, 3, 4]), repeat=5, number=200)
        theirs = best_of(lambda: reference.predict(np.array([0]), queries[:, None]), repeat=5, number=50)
    print(
        f"(b) GMR, T = 100, K = {model.n_components_}, D = 5: ours {ours * 1e6:.0f} us with condition() "
        f"precomputed, {ours_full * 1e6:.0f} us with gmr() (mean + covariance); PyPI gmr predict (mean only) "
        f"{theirs * 1e6:.0f} us; ratio gmr/ours {theirs / ours:.1f}x ({theirs / ours_full:.1f}x); "
        f"same means: {same}"
    )

    s = np.linspace(0.0, 1.0, 1000)
    a = np.column_stack([np.cos(3 * s), np.sin(5 * s)])
    b = np.column_stack([np.cos(3 * s**1.5), np.sin(5 * s**1.5)])
    compiled = _kernels()[2]
    dtw_s = best_of(lambda: dtw_distance(a, b), repeat=5)
    floor_s = best_of(lambda: compiled(a, b), repeat=5)
    print(
        f"(c) DTW of two 1000-sample 2-D curves: {dtw_s * 1e3:.1f} ms (target < 20 ms; distance "
        f"{dtw_distance(a, b):.3f}) | floor, the compiled loop alone: {floor_s * 1e3:.1f} ms"
    )


if __name__ == "__main__":
    main()
