"""Kinesthetic-teaching simulation speed

Prints the headless speed of the HOAP-3 scene (500 Hz physics with the drag IK every step, as a multiple of
real time; target >= 5x), the time of one drag-IK step (target < 0.2 ms) and the wall time of one recorded
3-second teacher demonstration of the box task (target < 1 s).

Run: ``.venv/bin/python benchmarks/bench_sim.py``
"""

import time

import mujoco
import numpy as np

from studio.sim.scene import Scene, SceneObject
from studio.sim.world import TIMESTEP, World
from studio.tasks.teacher import BOX_SIZE, demonstrate_box


def main(seconds: float = 20.0, ik_steps: int = 20000, demos: int = 10) -> None:
    world = World("hoap3", "right", Scene((SceneObject("box", "box", [0.18, -0.15, 0.0], BOX_SIZE),)))
    world.set_joint_positions(world.arm.rest)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(int(seconds)):
        world.set_target(world.arm.shoulder + [0.2, 0.0, -0.05] + rng.uniform(-0.05, 0.05, 3))
        world.step(1.0)
    wall = time.perf_counter() - start
    steps = int(seconds / TIMESTEP)
    print(f"simulation with drag IK: {seconds / wall:7.1f} x real time ({steps} steps at 500 Hz)")

    start = time.perf_counter()
    for _ in range(int(seconds / TIMESTEP)):
        mujoco.mj_step(world.model, world.data)
    wall = time.perf_counter() - start
    print(f"physics alone (mj_step): {seconds / wall:7.1f} x real time")

    start = time.perf_counter()
    for _ in range(ik_steps):
        world.ik_step()
    print(f"one drag IK step:        {(time.perf_counter() - start) / ik_steps * 1e3:7.4f} ms")

    start = time.perf_counter()
    recorded = demonstrate_box(demos, seed=1, world=world)
    wall = (time.perf_counter() - start) / demos
    attempts = np.mean([d.meta["attempt"] + 1 for d in recorded])
    print(
        f"one teacher demonstration ({recorded[0].duration:.1f} s recorded, {len(recorded[0].t)} samples): "
        f"{wall:.3f} s wall (mean of {demos}, {attempts:.1f} draws each)"
    )


if __name__ == "__main__":
    main()
