"""GET /api/tasks: the six tasks of the thesis as a session teaches them, with the lesson's words."""

from typing import Any

from fastapi import APIRouter

from studio.api.teaching_schemas import LessonPublic
from studio.tasks.lessons import LESSONS

router = APIRouter(tags=["tasks"])


@router.get("/tasks", response_model=list[LessonPublic])
async def list_tasks() -> list[dict[str, Any]]:
    """Every task: its title and one line of what to teach, the method and K that suit it, its variants."""
    return [lesson.view() for lesson in LESSONS.values()]
