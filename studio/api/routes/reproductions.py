"""Reproductions of the learned task in the current scene."""

from typing import Any

from fastapi import APIRouter

from studio.api.deps import SessionDep
from studio.api.schemas import ReproductionIn, ReproductionPublic

router = APIRouter(prefix="/sessions/{session_id}/reproductions", tags=["reproductions"])


@router.post("", response_model=ReproductionPublic, status_code=201)
def reproduce(body: ReproductionIn, session: SessionDep) -> dict[str, Any]:
    """Reproduce with a method from a start, play it on the simulated arm: trajectory, H, success."""
    start = None if body.start is None else body.start.model_dump()
    return session.reproduce(body.method, start)
