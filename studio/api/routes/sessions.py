"""Sessions: create, list, read, reconfigure, delete."""

from typing import Any

from fastapi import APIRouter, Response

from studio.api.deps import ManagerDep, SessionDep
from studio.api.schemas import SessionCreate, SessionUpdate
from studio.api.teaching_schemas import TeachingSessionPublic

router = APIRouter(prefix="/sessions", tags=["sessions"])


@router.post("", response_model=TeachingSessionPublic, status_code=201)
def create_session(body: SessionCreate, manager: ManagerDep) -> dict[str, Any]:
    """A new session for a robot, an arm and a task (the box task puts a box on the table)."""
    return manager.create(body.robot, body.arm, body.task).summary()


@router.get("", response_model=list[TeachingSessionPublic])
def list_sessions(manager: ManagerDep) -> list[dict[str, Any]]:
    """Every session, oldest first."""
    return manager.list()


@router.get("/{session_id}", response_model=TeachingSessionPublic)
def read_session(session: SessionDep) -> dict[str, Any]:
    """The session's robot, scene, demonstrations, model and jobs."""
    return session.summary()


@router.patch("/{session_id}", response_model=TeachingSessionPublic)
def update_session(body: SessionUpdate, session: SessionDep) -> dict[str, Any]:
    """Choose another robot or arm (the demonstrations stay; ``teaching`` says whether the robot learns
    from its own or imitates another's), task ("none" for a free task) or variant, and whether each drag
    of the hand in the studio records a demonstration."""
    summary = session.summary()
    if (body.robot, body.arm, body.task, body.variant) != (None, None, None, None):
        task = "keep" if body.task is None else None if body.task == "none" else body.task
        variant = "keep" if body.variant is None else body.variant
        summary = session.configure(body.robot, body.arm, task, variant)
    if body.record_each_drag is not None:
        summary = session.set_record_each_drag(body.record_each_drag)
    return summary


@router.delete("/{session_id}", status_code=204, response_class=Response)
def delete_session(session_id: str, session: SessionDep, manager: ManagerDep) -> Response:
    """Delete the session and its files (running jobs are stopped)."""
    manager.delete(session.id)
    return Response(status_code=204)
