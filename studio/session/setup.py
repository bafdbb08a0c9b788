"""Choosing the robot, the arm and the task; the objects on the table; the drag preference.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput, SceneError
from studio.session.checks import check_choice
from studio.session.data import default_start, task_scene
from studio.session.practice import same_scene
from studio.session.state import TASKS, SessionState
from studio.session.verdicts import check_demonstration
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.scene import Scene, SceneObject, place, place_object
from studio.sim.world import World
from studio.tasks.lessons import get_lesson


def replaced(
    objects: Sequence[SceneObject], robot: str, *, mirrored: bool
) -> tuple[list[SceneObject], list[dict[str, str]]]:
    """The learner's ``objects`` on ``robot``'s table (mirrored about y = 0 when the arm changes side, as its
    demonstrations are), and ``[{"name", "reason"}]`` of those that do not fit there, left out."""
    the_robot, placed, left_out = load_robot(robot), [], []
    for o in objects:
        position = o.position * np.array([1.0, -1.0, 1.0]) if mirrored else o.position
        try:
            placed.append(place_object(replace(o, position=position), the_robot))
        except SceneError as error:
            left_out.append({"name": o.name, "reason": str(error)})
    return placed, left_out


class SetupCommands(SessionState):
    """The session's setup commands."""

    def configure(
        self,
        robot: str | None = None,
        arm: str | None = None,
        task: str | None = "keep",
        variant: str | None = "keep",
    ) -> dict[str, Any]:
        """Choose the robot, the arm, the task (``None`` = free task) and its variant (stirring's location,
        the dots' reach; ``None`` = the task's default); ``"keep"`` leaves task or variant as they are.

        Every demonstration stays, belonging to the robot and arm that recorded it: the new robot learns
        from its own once it has some, and until then imitates the others through the correspondence map
        (the answer's ``teaching`` says which). The task's objects are put where the new arm reaches them
        and the learner's own objects are re-placed on the new robot's table (mirrored for the other arm;
        ``left_out_objects`` names those that do not fit there); a practice is forgotten. A new task or
        variant judges every demonstration by its success test again (a keep or leave-out chosen for the
        old task is dropped), so another task's demonstrations are left out of training.
        """
        with self._lock:
            self._idle("changing the robot")
            robot = self.robot if robot is None else robot
            arm = self.arm if arm is None else arm
            task = self.task if task == "keep" else task
            check_choice(robot, ROBOTS, "robot")
            check_choice(arm, ("left", "right"), "arm")
            check_choice(task, (*TASKS, None), "task")
            if variant == "keep":
                variant = self.variant if task == self.task else None
            if task is None and variant is not None:
                raise InvalidInput(f"variant: {variant!r}, a free task has no variants", field="variant")
            variant = None if task is None else get_lesson(task).check_variant(variant)
            old = (self.robot, self.arm, self.task, self.variant)
            # A new task, variant, robot or arm brings the task's objects where the arm reaches them; the
            # learner's own objects stay (mirrored with the arm), set on the new robot's table.
            scene, left_out = place(self.scene, load_robot(robot)), []
            if (robot, arm, task, variant) != old:
                ours = task_scene(task, robot, arm, variant)
                theirs = task_scene(self.task, self.robot, self.arm, self.variant).names
                kept = [o for o in self.scene if o.name not in theirs and o.name not in ours]
                kept, left_out = replaced(kept, robot, mirrored=arm != self.arm)
                scene = Scene((*ours, *kept))
            world = World(robot, arm, scene)
            default_start(world)
            self.robot, self.arm, self.task, self.scene, self._world = robot, arm, task, world.scene, world
            self.variant = variant
            if (robot, arm, task, variant) != old:
                self.practice = None
            if (task, variant) != old[2:]:  # each demonstration judged by the new task's success test
                self.checks = {
                    k: check_demonstration(d, task, self.scene) for k, d in self.demonstrations.items()
                }
            self._save()
            self._emit("session_configured", {"robot": robot, "arm": arm, "task": task, "variant": variant})
            self._emit("scene_changed", self.scene_view())
            return {**self.summary(), "left_out_objects": left_out}

    def set_record_each_drag(self, on: bool) -> dict[str, Any]:
        """Whether a drag of the hand in the studio records a demonstration (grab starts it, letting go
        stops it); kept in the session so that a reload or another browser shows it as it was left."""
        if not isinstance(on, bool):
            raise InvalidInput(f"record_each_drag: {on!r}, expected true or false", field="record_each_drag")
        with self._lock:
            if on != self.record_each_drag:
                self.record_each_drag = on
                self._save()
                self._emit("preferences_changed", {"record_each_drag": on})
            return self.summary()

    def has_scene(self, objects: Sequence[Mapping[str, Any]]) -> bool:
        """True if ``objects`` is the scene on the table now, exactly as :meth:`scene_view` gives it, and no
        demonstration is being recorded: putting it again changes nothing (not even the arm's posture)."""
        with self._lock:
            return not self._recording and [dict(o) for o in objects] == self.scene_view()["objects"]

    def set_scene(self, objects: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """Replace the objects on the table (validated and snapped by :mod:`studio.sim.scene`). A scene equal
        to the current one once snapped writes nothing and records nothing: it is on disk already."""
        with self._lock:
            self._idle("changing the scene")
            if not isinstance(objects, Sequence) or len(objects) > 32:
                raise InvalidInput("objects: a list of at most 32 objects", field="objects")
            scene = Scene(tuple(SceneObject.from_dict(o) for o in objects))
            needed = [o.name for o in task_scene(self.task, self.robot, self.arm, self.variant)]
            missing = [name for name in needed if name not in scene]
            if missing:
                raise InvalidInput(
                    f"objects: the {self.task} task needs the objects {needed}; missing {missing}",
                    field="objects",
                )
            world = self._world
            if world is not None and scene.geometry == self.scene.geometry:
                world.rearrange(scene)  # Only positions changed: no recompilation (PUT scene stays fast).
            else:
                world = World(self.robot, self.arm, scene)
            default_start(world)  # a new table: the arm back at the start, its hand above the table
            unchanged = world.scene.to_dict() == self.scene.to_dict()
            self.scene, self._world = world.scene, world
            if unchanged:
                return self.scene_view()
            if self.practice is not None and not same_scene(self.practice["scene"], self.scene.to_dict()):
                self.practice = None  # the practice was for the table as it was
            self._save()
            self._emit("scene_changed", self.scene_view())
            return self.scene_view()

    # --- commands: demonstrations ------------------------------------------------------------------------
