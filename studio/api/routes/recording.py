"""Kinesthetic recording driven by drag targets, as the browser does."""

from typing import Any

from fastapi import APIRouter

from studio.api.deps import SessionDep
from studio.api.schemas import RecordingPublic, TargetIn
from studio.api.teaching_schemas import CheckedDemonstrationPublic

router = APIRouter(prefix="/sessions/{session_id}/recording", tags=["recording"])


@router.get("", response_model=RecordingPublic)
def recording_state(session: SessionDep) -> dict[str, Any]:
    """Whether a demonstration is being recorded, and where the hand is."""
    return session.recording_state()


@router.post("/start", response_model=RecordingPublic)
def start_recording(session: SessionDep) -> dict[str, Any]:
    """Start sampling the arm at 100 Hz (409 if a recording is already running)."""
    return session.start_recording()


@router.post("/target", response_model=RecordingPublic)
def set_target(body: TargetIn, session: SessionDep) -> dict[str, Any]:
    """Move the drag target (where the hand is pulled) and advance the simulation by ``dt``."""
    return session.set_target(body.position, body.dt)


@router.post("/stop", response_model=CheckedDemonstrationPublic, status_code=201)
def stop_recording(session: SessionDep) -> dict[str, Any]:
    """End the recording and store the demonstration (409 if none is running)."""
    return session.stop_recording()
