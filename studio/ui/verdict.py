"""Each demonstration checked against the task: did it reach the goal, how long did it take, how smooth?

The session's verdict is used when it gives one (``session.checks[k]`` of :mod:`studio.session.verdicts`,
with whether the demonstration trains the model); otherwise :func:`judge` computes it here from the session's
data: the task's own success test (``studio.tasks``) on the hand path, in the scene as it stood when the
demonstration ended, and the hand's speed profile (a smooth reach has one or two speed peaks, a hesitant one
many).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import StudioError
from studio.session.teaching import usable
from studio.sim.scene import Scene
from studio.tasks import TASKS, get_task

SHORTEST = 0.5
"""A demonstration shorter than this [s] is too short to teach anything."""
PEAK_SHARE = 0.3
"""A speed peak counts when it reaches this share of the demonstration's top speed."""
SMOOTH_PEAKS = 3
"""At most this many speed peaks: smooth."""
SMOOTHING = 0.1
"""Width of the moving average over the hand's speed before its peaks are counted [s]."""


@dataclass(frozen=True)
class Verdict:
    """A demonstration's verdict: ``success`` (None when no task judges it), its duration [s], the speed
    peaks of its hand, and the sentence the panel shows."""

    success: bool | None
    duration: float
    peaks: int
    words: str
    computed_here: bool = True
    used: bool | None = None
    """Whether it trains the model (the session's answer; None when the session gave no check)."""
    kept: bool | None = None
    """The learner's choice: True keeps a demonstration that missed, None follows the check."""


def speed_peaks(t: np.ndarray, hand_path: np.ndarray) -> int:
    """The number of peaks of the hand's speed over ``PEAK_SHARE`` of its top, after a moving average of
    :data:`SMOOTHING` (one for a single smooth reach)."""
    t, x = np.asarray(t, float), np.asarray(hand_path, float)
    if len(t) < 3:
        return 0
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    width = max(1, int(round(SMOOTHING / max(float(np.median(np.diff(t))), 1e-9))))
    speed = np.convolve(speed, np.ones(width) / width, mode="same")
    top = float(speed.max()) if speed.size else 0.0
    if top <= 1e-6:
        return 0
    above = speed >= PEAK_SHARE * top
    inner = (speed[1:-1] >= speed[:-2]) & (speed[1:-1] > speed[2:]) & above[1:-1]
    return int(np.count_nonzero(inner))


def scene_at_end(demo: Demonstration, scene: Scene) -> Scene:
    """``scene`` with each object the demonstration saw where it stood at its end."""
    for name, track in demo.objects.items():
        if name in scene and len(track):
            scene = scene.moved(name, np.asarray(track)[-1])
    return scene


def judge(demo: Demonstration, task: str | None, scene: Scene, check: Any = None) -> Verdict:
    """The verdict on ``demo`` for ``task`` (a name in ``studio.tasks.TASKS`` or None) in ``scene``: the
    session's ``check`` when given (``session.checks[k]``), else computed here."""
    if isinstance(check, dict) and "reached" in check:
        success, duration = check["reached"], float(check.get("duration", demo.duration))
        peaks = int(check.get("speed_peaks", speed_peaks(demo.t, demo.hand_path)))
        used = usable(check)
        words = describe(success, duration, peaks, goal_noun(task))
        words += "" if used else " · left out of training"
        return Verdict(success, duration, peaks, words, False, used, check.get("keep"))
    given: Any = demo.meta.get("verdict")
    duration, peaks = float(demo.duration), speed_peaks(demo.t, demo.hand_path)
    if isinstance(given, dict) and "success" in given:
        success = given["success"]
        words = describe(success, duration, peaks, goal_noun(task))
        return Verdict(success, duration, peaks, words, computed_here=False)
    success = None
    if task in TASKS:
        try:
            success = bool(get_task(task).success(demo.hand_path, scene_at_end(demo, scene), False))
        except (StudioError, KeyError, ValueError, IndexError):  # the scene lacks what the task needs
            success = None
    return Verdict(success, duration, peaks, describe(success, duration, peaks, goal_noun(task)))


def goal_noun(task: str | None) -> str:
    """What the hand must reach, in the words of the lesson."""
    return "the box" if task == "box" else "the goal"


def describe(success: bool | None, duration: float, peaks: int, goal: str = "the goal") -> str:
    """The verdict in plain words, e.g. ``reached the box · 2.4 s · smooth``."""
    if duration < SHORTEST:
        reach = "too short to learn from"
    elif success is None:
        reach = "not checked (no task)"
    else:
        reach = f"reached {goal}" if success else f"missed {goal}"
    flow = "smooth" if peaks <= SMOOTH_PEAKS else f"hesitant ({peaks} starts and stops)"
    return f"{reach} · {duration:.1f} s · {flow}"
