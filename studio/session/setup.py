"""Choosing the robot, the arm and the task; the objects on the table; the drag preference.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from studio.exceptions import Conflict, InvalidInput
from studio.session.checks import check_choice
from studio.session.data import (
    task_scene,
)
from studio.session.state import TASKS, SessionState
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World


class SetupCommands(SessionState):
    """The session's setup commands."""

    def configure(self, robot: str | None = None, arm: str | None = None, task: str | None = "keep") -> dict:
        """Choose the robot, the arm and the task (``None`` = free task; ``"keep"`` leaves it).

        Changing robot or arm needs a session without demonstrations (:class:`Conflict` otherwise) and puts
        the task's box where the new arm reaches.
        """
        with self._lock:
            self._idle("changing the robot")
            robot = self.robot if robot is None else robot
            arm = self.arm if arm is None else arm
            task = self.task if task == "keep" else task
            check_choice(robot, ROBOTS, "robot")
            check_choice(arm, ("left", "right"), "arm")
            check_choice(task, (*TASKS, None), "task")
            if (robot, arm) != (self.robot, self.arm) and self.demonstrations:
                raise Conflict(
                    "robot/arm: the demonstrations were recorded on another arm; delete them first"
                )
            # A new task, robot or arm brings the task's objects where the arm reaches them; the learner's
            # own objects stay.
            scene = self.scene
            if (robot, arm, task) != (self.robot, self.arm, self.task):
                ours = task_scene(task, robot, arm)
                theirs = task_scene(self.task, self.robot, self.arm).names
                kept = tuple(o for o in self.scene if o.name not in theirs and o.name not in ours)
                scene = Scene((*ours, *kept))
            scene = place(scene, load_robot(robot))
            world = World(robot, arm, scene)
            self.robot, self.arm, self.task, self.scene, self._world = robot, arm, task, world.scene, world
            self._save()
            self._emit("session_configured", {"robot": robot, "arm": arm, "task": task})
            self._emit("scene_changed", self.scene_view())
            return self.summary()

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

    def set_scene(self, objects: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """Replace the objects on the table (validated and snapped by :mod:`studio.sim.scene`)."""
        with self._lock:
            self._idle("changing the scene")
            if not isinstance(objects, Sequence) or len(objects) > 32:
                raise InvalidInput("objects: a list of at most 32 objects", field="objects")
            scene = Scene(tuple(SceneObject.from_dict(o) for o in objects))
            if self.task == "box" and "box" not in scene:
                raise InvalidInput("objects: the box task needs an object named 'box'", field="objects")
            world = self._world
            if world is not None and scene.geometry == self.scene.geometry:
                world.rearrange(scene)  # Only positions changed: no recompilation (PUT scene stays fast).
            else:
                world = World(self.robot, self.arm, scene)
            self.scene, self._world = world.scene, world
            self._save()
            self._emit("scene_changed", self.scene_view())
            return self.scene_view()

    # --- commands: demonstrations ------------------------------------------------------------------------
