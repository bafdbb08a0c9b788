"""Ready-made tasks of the thesis's experiments: a scene, a scripted teacher, a success test, the default
weights and the reproduction method that suits each (issue 7)."""

from __future__ import annotations

from studio.exceptions import InvalidInput
from studio.tasks.base import Task
from studio.tasks.box import BOX

TASKS: dict[str, Task] = {BOX.name: BOX}
"""The tasks by name."""


def get_task(name: str) -> Task:
    """The task called ``name``; :class:`InvalidInput` listing the names otherwise."""
    if name not in TASKS:
        raise InvalidInput(f"task: {name!r}, expected one of {sorted(TASKS)}", field="task")
    return TASKS[name]


__all__ = ["TASKS", "Task", "get_task"]
