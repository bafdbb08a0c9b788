"""The six tasks as a session teaches them: the lesson's words, the table a session starts on, the
variants the learner picks (stirring's location A-D, the dots' reach), the reproduction method and K that
suit the task in a session, and the success test of the session's one arm.

A session drives one arm: the bucket task's two-handed test (:func:`studio.tasks.bucket.success`) becomes
the test of the session's hand on its own handle (:func:`bucket_hand_success`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput
from studio.sim.scene import Scene
from studio.tasks import TASKS, box, bucket, dots, stirring

Judge = Callable[[np.ndarray, Scene, bool, str], bool]
"""``judge(hand_path (T, 3), scene, collided, arm) -> bool``: the task's success test for one arm."""


@dataclass(frozen=True)
class Lesson:
    """A task as a session teaches it.

    Attributes
    ----------
    task : str
        Name in :data:`studio.tasks.TASKS`.
    title : str
        The lesson's plain title.
    teach : str
        One line: what the learner teaches.
    method : str
        The reproduction method that succeeds on this task in a session (with the obstacle, for the box),
        named by the lesson; the studio's Try it starts on gamma-IK, which weighs the views (3.29).
    components : int or "auto"
        K of each frame's GMM that suits the task ("auto": by BIC; a circle, or a reach that must end
        within 2 cm, needs more Gaussians than BIC picks from three demonstrations).
    option : str or None
        Name of the task's variant argument ("location", "reach"), None for a task without variants.
    variants : tuple of str
        The variants, the first being the default.
    scene_of : callable, optional
        ``scene_of(robot, arm, **{option: variant}) -> Scene``, the session's table when it is not the
        task's ``default_scene`` (the box without its obstacle; the dots where the arm reaches them).
    """

    task: str
    title: str
    teach: str
    method: str
    components: int | str = "auto"
    option: str | None = None
    variants: tuple[str, ...] = ()
    scene_of: Callable[..., Scene] | None = field(default=None, repr=False)

    def check_variant(self, variant: str | None) -> str | None:
        """``variant`` (None: the default), or :class:`InvalidInput` naming the accepted ones."""
        if variant is None:
            return self.variants[0] if self.variants else None
        if variant not in self.variants:
            accepted = list(self.variants) or "none (this task has no variants)"
            raise InvalidInput(f"variant: {variant!r}, expected one of {accepted}", field="variant")
        return variant

    def _options(self, variant: str | None) -> dict[str, Any]:
        variant = self.check_variant(variant)
        return {} if self.option is None else {self.option: variant}

    def scene(self, robot: str, arm: str, variant: str | None = None) -> Scene:
        """The table a session of this task starts on, placed on ``robot``'s table."""
        make = self.scene_of or TASKS[self.task].default_scene
        return make(robot, arm, **self._options(variant))

    def demonstrate(
        self, robot: str, arm: str, count: int, seed: int, variant: str | None = None
    ) -> list[Demonstration]:
        """Show me: ``count`` demonstrations by the task's scripted teacher (:class:`Demonstration`)."""
        make: Callable[..., list[Demonstration]] = TASKS[self.task].demonstrate
        return list(make(robot, arm, count, seed, **self._options(variant)))

    def judge(self, hand_path: np.ndarray, scene: Scene, collided: bool, arm: str) -> bool:
        """The task's success test on the session's hand path (T, 3)."""
        if self.task == "bucket":
            return bucket_hand_success(hand_path, scene, collided, arm)
        return bool(TASKS[self.task].success(np.asarray(hand_path, float), scene, collided))

    def view(self) -> dict[str, Any]:
        """JSON-safe description for the studio and the API."""
        task = TASKS[self.task]
        return {
            "name": self.task,
            "title": self.title,
            "teach": self.teach,
            "description": task.description,
            "method": self.method,
            "components": self.components,
            "option": self.option,
            "variants": list(self.variants),
        }


def bucket_hand_success(hand_path: np.ndarray, scene: Scene, collided: bool, arm: str) -> bool:
    """One hand of the bucket task: it passes within :data:`studio.tasks.bucket.GRASP_TOLERANCE` of its
    handle's grip point and ends that close to it pulled :data:`studio.tasks.bucket.PULL` toward the robot;
    no contact (the half of :func:`studio.tasks.bucket.success` for ``arm``)."""
    path = np.asarray(hand_path, float).reshape(-1, 3)
    grip = bucket.grip_point(scene, arm)
    pulled = grip - np.array([bucket.PULL, 0.0, 0.0])
    near = np.linalg.norm(path - grip, axis=1).min() < bucket.GRASP_TOLERANCE
    return bool(not collided and near and np.linalg.norm(path[-1] - pulled) < bucket.GRASP_TOLERANCE)


def _box_scene(robot: str, arm: str) -> Scene:
    """The box alone: the learner puts the obstacle in the way (:func:`studio.tasks.box.default_scene` has
    it)."""
    return box.default_scene(robot, arm, obstacle=False)


LESSONS: Mapping[str, Lesson] = MappingProxyType(
    {
        "box": Lesson(
            "box",
            "Put the hand in the box",
            "Move the hand from where it starts into the box, coming down over its opening.",
            "potential-field",
            scene_of=_box_scene,
        ),
        "chess": Lesson(
            "chess",
            "Take the chess piece from above",
            "Bring the hand over the piece and down onto it, never through the red zones beside it.",
            "gamma-ik",
            components=5,  # BIC's 2-3 round the descent off: the hand ends 2.2 cm from the grasp point
        ),
        "sugar": Lesson(
            "sugar",
            "Bring the sugar to the mouth",
            "Take the sugar from the box with the hand on its side, then lift it to the mouth.",
            "constraint-ik",
        ),
        "bucket": Lesson(
            "bucket",
            "Pull the bucket by its handle",
            "Put the hand down on the bucket's handle, close it and pull the bucket toward the robot.",
            "gamma-ik",
        ),
        "stirring": Lesson(
            "stirring",
            "Stir the fondue",
            "Bring the hand over the saucepan and stir in circles, staying inside the rim.",
            "gamma-ik",
            components=10,
            option="location",
            variants=tuple(stirring.LOCATIONS),
        ),
        "dots": Lesson(
            "dots",
            "Touch the dot",
            "Reach for the dot on the table and touch it, across the body or on the hand's own side.",
            "gamma-ik",
            components=5,  # with BIC's 3 the reach across grazes the table on the way
            option="reach",
            variants=dots.REACHES,
            scene_of=dots.demonstration_scene,
        ),
    }
)
"""The lesson of every task, by name."""


def get_lesson(task: str) -> Lesson:
    """The lesson of ``task``; :class:`InvalidInput` listing the tasks otherwise."""
    if task not in LESSONS:
        raise InvalidInput(f"task: {task!r}, expected one of {sorted(LESSONS)}", field="task")
    return LESSONS[task]
