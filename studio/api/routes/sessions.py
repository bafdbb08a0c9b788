"""Sessions: create, list, read, reconfigure, delete."""

from typing import Any

from fastapi import APIRouter, Request, Response

from studio.api.commands import run_command
from studio.api.deps import ManagerDep, SessionDep, SessionIdDep, get_session_id
from studio.api.owners import caller_owner, new_owner_key, owner_of_key, presented_key
from studio.api.schemas import SessionCreate, SessionUpdate
from studio.api.teaching_schemas import TeachingSessionPublic
from studio.session.session import Session

router = APIRouter(prefix="/sessions", tags=["sessions"])


@router.post("", response_model=TeachingSessionPublic, status_code=201)
def create_session(body: SessionCreate, request: Request, manager: ManagerDep) -> dict[str, Any]:
    """A new session for a robot, an arm and a task (the box task puts a box on the table). The answer's
    ``owner_key`` (the caller's ``X-Owner-Key`` if it sent one) is what commands it when the studio has a
    token."""
    key = presented_key(request.headers, request.cookies) or new_owner_key()
    session = manager.create(body.robot, body.arm, body.task, owner=owner_of_key(key))
    return {**session.summary(), "owner_key": key}


@router.get("", response_model=list[TeachingSessionPublic])
async def list_sessions(request: Request) -> list[dict[str, Any]]:
    """Every session, oldest first; with a token, the caller's own (those of its ``X-Owner-Key``).
    Answered from snapshots on the event loop: it waits for no command and no worker."""
    settings, sessions = request.app.state.settings, request.app.state.manager.list()
    if settings.token is None:
        return sessions
    owner = caller_owner(request.headers, request.cookies)
    return [s for s in sessions if owner is not None and s.get("owner") == owner]


@router.get("/{session_id}", response_model=TeachingSessionPublic)
async def read_session(session_id: str, request: Request) -> dict[str, Any]:
    """The session's robot, scene, demonstrations, model and jobs (a damaged one: why it is damaged).
    Answered from the session's snapshot on the event loop: it waits for no command and no worker."""
    return request.app.state.manager.summary(await get_session_id(session_id, request))


@router.patch("/{session_id}", response_model=TeachingSessionPublic)
async def update_session(body: SessionUpdate, session: SessionDep, request: Request) -> dict[str, Any]:
    """Choose another robot or arm (the demonstrations stay; ``teaching`` says whether the robot learns
    from its own or imitates another's), task ("none" for a free task) or variant, and whether each drag
    of the hand in the studio records a demonstration (a long command: a new robot builds a new world)."""
    return await run_command(request, session, _update, session, body)


def _update(session: Session, body: SessionUpdate) -> dict[str, Any]:
    summary = session.summary()
    if (body.robot, body.arm, body.task, body.variant) != (None, None, None, None):
        task = "keep" if body.task is None else None if body.task == "none" else body.task
        variant = "keep" if body.variant is None else body.variant
        summary = session.configure(body.robot, body.arm, task, variant)
    if body.record_each_drag is not None:
        summary = session.set_record_each_drag(body.record_each_drag)
    return summary


@router.delete("/{session_id}", status_code=204, response_class=Response)
def delete_session(session_id: SessionIdDep, manager: ManagerDep) -> Response:
    """Delete the session and its files (running jobs are stopped); a damaged session too."""
    manager.delete(session_id)
    return Response(status_code=204)
