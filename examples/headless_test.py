"""A headless check of the whole loop, for CI or a lab's test bench: assertions, no browser, no server.

A notebook-style script (``# %%`` cells) that exits non-zero when the studio misbehaves. It checks that a
trained box task reproduces, that an obstacle blocks it, that relearning brings success back and runs the
same twice with one seed, and that an exported session imports with the same demonstrations.
"""

# %% A throw-away sessions folder, without Rerun recordings (faster).
import tempfile
from pathlib import Path

import numpy as np

import studio

folder = Path(tempfile.mkdtemp(prefix="rbd-headless-"))
lab = studio.open(folder / "sessions", recording=False)

# %% Demonstrate and train.
with lab.create(task="box") as session:
    demonstrations = session.demonstrate(4, seed=1)
    assert len(session.demonstrations) == 4
    assert all(np.all(np.isfinite(d.joint_angles)) for d in demonstrations)
    session.train(alphas=(0.2, 0.3, 0.5))

    # %% The free table: the learned motion reaches the box.
    free = session.reproduce("ds")
    assert free.success, free.info
    assert free.hand_path.shape == free.simulated_hand_path.shape and free.hand_path.shape[1] == 3

    # %% A wall in the way: blocked; relearning finds a way round, and a second run with the seed agrees.
    wall = {"name": "wall", "kind": "obstacle", "position": [0.18, -0.20, 0.0], "size": [0.10, 0.03, 0.10]}
    session.set_scene([*session.scene, wall])
    assert not session.reproduce("ds").success
    progress: list[int] = []
    first = session.relearn("taguchi", budget=60, seed=1, progress=lambda k, n, t: progress.append(k))
    first = first.wait(timeout=600)
    assert first.status == "done" and first.success, first.info
    assert progress == list(range(1, first.rewards.size + 1))
    again = session.relearn("taguchi", budget=60, seed=1).wait(timeout=600)
    np.testing.assert_allclose(again.rewards, first.rewards)

    # %% Export, import: the same demonstrations, bit for bit.
    copy = lab.import_archive(session.export(folder / "box.zip"))
    for k, demo in session.demonstrations.items():
        np.testing.assert_array_equal(copy.demonstrations[k].joint_angles, demo.joint_angles)

lab.close()
print(f"headless check passed: {first.rewards.size} trials to get round the wall; session {session.id}")
