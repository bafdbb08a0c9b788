"""Timing of the chapter-3 IK: constraint-based IK (3.47) of a 100-step HOAP-3 arm trajectory, and the whole
gamma search (3.34)-(3.40).

The thesis reports about 30 s per trajectory for its gamma descent on a 2.4 GHz Pentium IV (3.5). Run with
``.venv/bin/python benchmarks/bench_ik.py``; it prints median times over repeats.
"""

import time
from collections.abc import Callable

import numpy as np

from studio.learn import reproduce as rep
from studio.learn.ik import constraint_ik, forward_many
from studio.learn.kinematics import Hoap3ArmGeometry

T = 100


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _model(arm: Hoap3ArmGeometry) -> rep.TaskModel:
    t = np.linspace(0.0, 2.0, T)
    s = 3 * (t / 2) ** 2 - 2 * (t / 2) ** 3
    start, lift = np.array([0.06, -0.14, -0.2]), np.array([0.0, 0.0, 0.02])
    demos = []
    for dy in (-0.03, -0.01, 0.01, 0.03):
        cup = np.array([0.18, -0.10 + dy, -0.08])
        q = np.array([arm.inverse(p, 0.5) for p in start + np.outer(s, cup + lift - start)])
        hand = forward_many(arm, q)[0]
        demos.append(
            rep.DemoArrays(t, q, hand, {"cup": np.tile(cup, (T, 1))}, (t > 1.5).astype(float), "right")
        )
    return rep.fit_task_model(demos, n_components=5, alphas=(0.2, 0.2, 0.6), n_samples=T)


def main() -> None:
    arm = Hoap3ArmGeometry("right", shoulder=(0.0, -0.1, 0.0))
    model = _model(arm)
    cup = np.array([0.18, -0.15, -0.08])
    tg = rep._arm_targets(model, arm, False, {"cup": cup}, {}, 1.0, np.zeros(3), 0.05)
    w = rep._weighted(tg, 4, T)
    q0 = rep._start_posture(arm, tg, w, tg.mean["joints"])

    def solve() -> np.ndarray:
        return constraint_ik(
            arm, q0, tg.mean["joints"], w["joints"], tg.mean["hand"], w["hand"],
            object_target=tg.mean["object:cup"][None], w_y=w["object:cup"][None],
            object_path=tg.object_path["object:cup"][None],
        )  # fmt: skip

    ik_s = _median_time(solve, 50)
    print(f"constraint-based IK (3.47), {T}-step HOAP-3 arm trajectory: {1e3 * ik_s:.2f} ms (target < 10 ms)")
    one = {"right": arm}
    full_s = _median_time(lambda: rep.reproduce(model, one, objects={"cup": cup}, method="constraint-ik"), 20)
    print(f"reproduce(method='constraint-ik'), one arm, start posture and H included: {1e3 * full_s:.2f} ms")
    result = rep.reproduce(model, one, objects={"cup": cup}, method="gamma-ik")
    search_s = _median_time(lambda: rep.reproduce(model, one, objects={"cup": cup}, method="gamma-ik"), 5)
    n_eval = result.search.explored_gamma.size
    print(
        f"whole gamma search (3.34)-(3.40), one arm: {search_s:.3f} s (target < 0.5 s), "
        f"{n_eval} H evaluations, gamma* = {result.gamma:.3f}, H* = {result.H:.4f}"
    )
    print("thesis (Pentium IV 2.4 GHz): about 30 s per trajectory for the gamma descent")


if __name__ == "__main__":
    main()
