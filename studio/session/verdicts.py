"""The check of a demonstration when it is added: did it reach the task's goal, how long, how smooth.

A demonstration that did not reach the goal is left out of training unless the learner keeps it
(:func:`studio.session.teaching.usable`); the verdict is stored in ``session.json`` beside the list of
demonstrations and shown with each of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.sim.scene import Scene, SceneObject
from studio.tasks.lessons import get_lesson

PEAK_FLOOR = 0.2
"""A speed peak counts when it is above this fraction of the demonstration's top hand speed."""
SMOOTH_PEAKS = 3
"""A demonstration with at most this many hand-speed peaks reads as smooth (one stroke per phase)."""


def scene_of(demo: Demonstration, scene: Scene) -> Scene:
    """``scene`` with each object the demonstration recorded where it was at the demonstration's start."""
    return Scene(
        tuple(
            SceneObject(o.name, o.kind, demo.objects[o.name][0], o.size) if o.name in demo.objects else o
            for o in scene
        )
    )


def speed_peaks(demo: Demonstration) -> int:
    """Local maxima of the hand speed above :data:`PEAK_FLOOR` of its maximum (a smooth stroke has one)."""
    t = np.asarray(demo.t, float)
    if t.size < 3:
        return 0
    speed = np.linalg.norm(np.gradient(np.asarray(demo.hand_path, float), t, axis=0), axis=1)
    kernel = np.ones(5) / 5.0
    speed = np.convolve(speed, kernel, mode="same")  # 50 ms at 100 Hz: the hand's tremor is not a stroke
    top = float(speed.max())
    if top <= 0.0:
        return 0
    inner = speed[1:-1]
    peaks = (inner > speed[:-2]) & (inner >= speed[2:]) & (inner > PEAK_FLOOR * top)
    return int(peaks.sum())


def check_demonstration(demo: Demonstration, task: str | None, scene: Scene) -> dict[str, Any]:
    """The verdict on ``demo``: who recorded it (``robot``, ``arm``), ``reached`` (the task's success
    test on its hand path, in ``scene`` with the recorded object positions; None for a free task),
    ``duration`` [s], ``speed_peaks``, ``smooth``, ``keep`` (None: follow ``reached``) and ``words``."""
    peaks = speed_peaks(demo)
    reached: bool | None = None
    if task is not None:
        try:
            reached = get_lesson(task).judge(demo.hand_path, scene_of(demo, scene), False, demo.arm)
        except KeyError:  # the scene lacks the task's object: nothing to reach
            reached = False
    words = {
        None: "Recorded (a free task has no goal to check).",
        True: "It reached the goal.",
        False: "It did not reach the goal: it is left out of training unless you keep it.",
    }[reached]
    return {
        "robot": demo.robot,
        "arm": demo.arm,
        "reached": reached,
        "duration": demo.duration,
        "speed_peaks": peaks,
        "smooth": peaks <= SMOOTH_PEAKS,
        "keep": None,
        "words": words,
    }
