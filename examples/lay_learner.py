"""Teach the robot to put something in a box, then watch it cope with an obstacle.

A notebook-style script (each ``# %%`` is a cell in Jupyter or VS Code); run it with ``python
examples/lay_learner.py``. Sessions go to ``$STUDIO_SESSIONS`` or ``./sessions``: open the studio
(``studio serve``) afterwards and the session is there, with its paths and trials.
"""

# %% Open the studio and start a session: the HOAP-3 robot, its right arm, the box task.
import studio

lab = studio.open()
session = lab.create(robot="hoap3", arm="right", task="box")
print("session", session.id, "- objects on the table:", [o["name"] for o in session.scene])

# %% Show it: here the scripted teacher drags the arm into the box four times (in the browser, you do).
demonstrations = session.demonstrate(4, seed=1)
print(f"{len(demonstrations)} demonstrations, each {demonstrations[0].duration:.1f} s long")

# %% Teach: the studio learns what stayed the same across the demonstrations.
model = session.train(alphas=(0.2, 0.3, 0.5))
print("what it learned:", model["explanation"])

# %% Try it: the robot reproduces the task on its own.
attempt = session.reproduce("ds")
away = 100 * attempt.info["reached_distance"]
print("reaches the box:", attempt.success, f"(the hand ends {away:.1f} cm from the goal)")

# %% Put a wall between the hand and the box: the learned motion runs into it.
wall = {"name": "wall", "kind": "obstacle", "position": [0.18, -0.20, 0.0], "size": [0.10, 0.03, 0.10]}
session.set_scene([*session.scene, wall])
blocked = session.reproduce("ds")
touched = blocked.info["collided_with"]
print("with the wall:", "succeeds" if blocked.success else f"fails, it touches {touched}")

# %% Let it practise: trial and error (the extended Taguchi method), printing each attempt.
def show(done: int, total: int, trial: dict) -> None:
    print(f"  trial {done:>2}/{total}: reward {trial['reward']:8.2f}", "success" if trial["success"] else "")


practice = session.relearn("taguchi", budget=60, seed=1, progress=show).wait(timeout=600)
verdict = "it gets around the wall" if practice.success else "still stuck"
print(f"after practising: {verdict} ({practice.rewards.size} trials)")

# %% Close the studio: the recording and every file are on disk.
lab.close()
