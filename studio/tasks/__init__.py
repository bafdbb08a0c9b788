"""Ready-made tasks of the thesis's experiments: a scene, a scripted teacher, a success test, the default
weights and the reproduction method that suits each (issue 7)."""

from __future__ import annotations

from studio.exceptions import InvalidInput
from studio.tasks.base import Task
from studio.tasks.box import BOX
from studio.tasks.bucket import BUCKET
from studio.tasks.chess import CHESS
from studio.tasks.dots import DOTS
from studio.tasks.stirring import STIRRING
from studio.tasks.sugar import SUGAR

TASKS: dict[str, Task] = {t.name: t for t in (BOX, CHESS, SUGAR, BUCKET, STIRRING, DOTS)}
"""The tasks by name."""


def get_task(name: str) -> Task:
    """The task called ``name``; :class:`InvalidInput` listing the names otherwise."""
    if name not in TASKS:
        raise InvalidInput(f"task: {name!r}, expected one of {sorted(TASKS)}", field="task")
    return TASKS[name]


__all__ = ["TASKS", "Task", "get_task"]
