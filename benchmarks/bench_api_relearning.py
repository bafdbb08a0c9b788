"""A relearning trial through the API beside a plain Python loop of its 400 collision checks (#15, 4.6-4.8).

An in-process app (``create_app`` with its lifespan, as ``studio serve`` runs it, recording on, the compiled
kernels warmed as ``serve`` warms them) makes a box
session with an obstacle, then ``POST .../relearning`` runs eNAC (the studio's settings) for 600 and for
3,000 trials. Printed per trial (wall): the job (its ``finished - created``), the same run in-process
(``registry.run`` on the same problem, no job around it), and the floor, a plain Python loop of the 400
``mj_kinematics`` + ``mj_collision`` calls of one rollout (unbatched), measured in the same run.

Run: ``.venv/bin/python benchmarks/bench_api_relearning.py [--budgets 600 3000]``. Prints figures.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import tempfile
import time
from pathlib import Path

import httpx
import mujoco
import numpy as np

from studio.api.app import create_app
from studio.api.settings import Settings
from studio.learn.improve.registry import run
from studio.serve import warm_kernels
from studio.session.job import METHOD_SETTINGS

OBSTACLE = {"name": "wall", "kind": "obstacle", "position": [0.18, -0.2, 0.0], "size": [0.1, 0.03, 0.1]}


def plain_loop_ms(problem, repeats: int = 20) -> float:
    """Median wall time of 400 mj_kinematics + mj_collision calls from a Python loop [ms]."""
    c = problem.setup.collision
    m, d, index = c.model, c.data, c._qslice
    postures = np.linspace(problem.setup.start_joints, problem.setup.goal_joints, 400)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for q in postures:
            d.qpos[index] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


async def main(budgets: list[int]) -> None:
    warm_kernels()  # as ``studio serve`` does once it listens
    with tempfile.TemporaryDirectory() as root:
        app = create_app(Settings(sessions=Path(root)))
        async with app.router.lifespan_context(app):
            client = httpx.AsyncClient(
                transport=httpx.ASGITransport(app=app), base_url="http://127.0.0.1:8000"
            )
            sid = await client.post("/api/sessions", json={"robot": "hoap3", "arm": "right", "task": "box"})
            sid = sid.json()["id"]
            base = f"/api/sessions/{sid}"
            await client.post(f"{base}/demonstrations/auto", json={"count": 6, "seed": 1})
            await client.post(f"{base}/model", json={"components": 3})
            box = (await client.get(f"{base}/scene")).json()["objects"][0]
            await client.put(f"{base}/scene", json={"objects": [box, OBSTACLE]})
            session = app.state.manager.get(sid)
            for budget in budgets:
                body = {"method": "nac", "budget": budget, "seed": 0, "stop": "convergence"}
                job = (await client.post(f"{base}/relearning", json=body)).json()
                url = f"{base}/relearning/{job['id']}"
                while (state := (await client.get(url)).json())["status"] == "running":
                    await asyncio.sleep(0.5)  # each GET serialises every trial: poll seldom
                trials = len(state["trials"])
                api_ms = 1e3 * (state["finished"] - state["created"]) / trials
                problem = session.rollout.relearning_problem(**session._rollout_inputs(), start=None, seed=0)
                start = time.perf_counter()
                result = run("nac", problem, budget, 0, stop="convergence", **METHOD_SETTINGS["nac"])
                plain_ms = 1e3 * (time.perf_counter() - start) / len(result.history)
                floor = plain_loop_ms(problem)
                load = os.getloadavg()[0]
                print(f"{trials} trials ({state['status']}): through the API {api_ms:.2f} ms a trial | "
                      f"in-process {plain_ms:.2f} ms | floor, a Python loop of 400 collision checks: "
                      f"{floor:.2f} ms ({api_ms / floor:.2f}x; target <= 1x); load {load:.1f}")  # fmt: skip
            await client.aclose()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budgets", type=int, nargs="+", default=[600, 3000])
    asyncio.run(main(parser.parse_args().budgets))
