"""For a class: the same lesson on every screen, the thesis's knobs one at a time, and numbers to compare.

A notebook-style script (``# %%`` cells). Every run is seeded, so a class that runs it gets the same
numbers. It shows (1) what the frame weights alpha of (3.29) change, (2) the three relearning methods of
chapter 4 on the same obstacle with the same budget, (3) a task taught on HOAP-3 reproduced on HOAP-2.
"""

# %% One session per question, all in the same sessions folder ($STUDIO_SESSIONS or ./sessions).
import numpy as np

import studio

lab = studio.open()
session = lab.create(robot="hoap3", arm="right", task="box")
session.demonstrate(4, seed=2)

# %% (1) The weights alpha_1..3 of the cost H (3.29): joints, hand, hand relative to the box.
for alphas in [(0.8, 0.1, 0.1), (0.1, 0.8, 0.1), (0.1, 0.1, 0.8)]:
    session.train(alphas=alphas)
    result = session.reproduce("gamma-ik")
    away = 100 * result.info["reached_distance"]
    print(f"alpha={alphas}: H={result.cost:5.2f}, hand {away:.1f} cm off the goal, success {result.success}")

# %% (2) NAC (4.5), the extended Taguchi method (4.7) and CMA-ES with the same obstacle, budget and seed.
session.train(alphas=(0.2, 0.3, 0.5))
wall = {"name": "wall", "kind": "obstacle", "position": [0.18, -0.20, 0.0], "size": [0.10, 0.03, 0.10]}
session.set_scene([*session.scene, wall])
print("method    trials  success  best reward")
for method in ("nac", "taguchi", "cmaes"):
    run = session.relearn(method, budget=30, seed=1).wait(timeout=600)
    best = np.max(run.rewards) if run.rewards.size else float("nan")
    print(f"{method:<9} {run.rewards.size:>6}  {run.success!s:<7}  {best:11.2f}")

# %% (3) Teach on one robot, reproduce on another through the correspondence map (3.4.1).
smaller = session.reproduce("gamma-ik", imitator="hoap2")
print(f"HOAP-2 imitating HOAP-3: {smaller.joint_angles.shape[0]} samples, success {smaller.success}")

# %% Hand the session to the class: one archive file that `studio serve` imports (POST /api/sessions/import).
archive = session.export("lesson-box.rbd.zip")
print("archive:", archive, f"{archive.stat().st_size // 1024} KiB")
lab.close()
