"""The objects on the table of a session."""

from typing import Any

from fastapi import APIRouter, Response

from studio.api.answers import json_answer
from studio.api.deps import SessionDep
from studio.api.schemas import SceneIn, ScenePublic

router = APIRouter(prefix="/sessions/{session_id}/scene", tags=["scene"])


@router.get("", response_model=ScenePublic)
async def read_scene(session: SessionDep) -> Response:
    """The objects on the table (read without the session's lock: the scene is replaced whole)."""
    return json_answer(session.scene_view())


@router.put("", response_model=ScenePublic)
def set_scene(body: SceneIn, session: SessionDep) -> dict[str, Any]:
    """Replace the objects (checked against the table and the robot; resting kinds snap onto the table)."""
    return session.set_scene([o.model_dump() for o in body.objects])
