"""The session's practice: the relearning job whose best trial the "ds" reproduction plays."""

from typing import Any

from fastapi import APIRouter

from studio.api.deps import SessionDep
from studio.api.teaching_schemas import PracticeDetails, TeachingSessionPublic

router = APIRouter(prefix="/sessions/{session_id}/practice", tags=["relearning"])


@router.get("", response_model=PracticeDetails)
def read_practice(session: SessionDep) -> dict[str, Any]:
    """The practice, its trials and best hand path, and which model plays "ds" now (404 without one)."""
    return session.practice_details()


@router.delete("", response_model=TeachingSessionPublic)
def forget_practice(session: SessionDep) -> dict[str, Any]:
    """Back to the taught model: "ds" no longer plays the practice (its job and trials stay)."""
    return session.forget_practice()
