"""The objects on the table of a session."""

from typing import Any

from fastapi import APIRouter, Response
from starlette.concurrency import run_in_threadpool

from studio.api.answers import json_answer, without_waiting
from studio.api.deps import SessionDep
from studio.api.schemas import SceneIn, ScenePublic

router = APIRouter(prefix="/sessions/{session_id}/scene", tags=["scene"])


@router.get("", response_model=ScenePublic)
async def read_scene(session: SessionDep) -> Response:
    """The objects on the table (read without the session's lock: the scene is replaced whole)."""
    return json_answer(session.scene_view())


@router.put("", response_model=ScenePublic)
async def set_scene(body: SceneIn, session: SessionDep) -> Any:
    """Replace the objects (checked against the table and the robot; resting kinds snap onto the table).
    The scene as it is already answers at once, from the event loop: nothing to write or to check."""
    objects = [o.model_dump() for o in body.objects]
    if await without_waiting(session, lambda: session.has_scene(objects)):
        return json_answer(session.scene_view())
    return await run_in_threadpool(session.set_scene, objects)
