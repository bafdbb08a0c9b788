"""Reproductions of the learned task in the current scene."""

from typing import Any

from fastapi import APIRouter, Path, Request

from studio.api.commands import run_command
from studio.api.deps import SessionDep
from studio.api.schemas import ReproductionIn, ReproductionPublic, ReproductionSummary

router = APIRouter(prefix="/sessions/{session_id}/reproductions", tags=["reproductions"])
Index = Path(ge=0, le=10**9, description="reproduction id")


@router.post("", response_model=ReproductionPublic, status_code=201)
async def reproduce(body: ReproductionIn, session: SessionDep, request: Request) -> dict[str, Any]:
    """Reproduce with a method from a start, play it on the simulated arm: trajectory, H, success.

    With ``imitator`` another robot than the session's reproduces the task demonstrated on the session's
    robot (the correspondence problem, 3.4.1), in the scene rescaled to its workspace.
    """
    start = None if body.start is None else body.start.model_dump()
    return await run_command(request, session, session.reproduce, body.method, start, imitator=body.imitator)


@router.get("", response_model=list[ReproductionSummary])
def list_reproductions(session: SessionDep) -> list[dict[str, Any]]:
    """The session's last 50 reproductions, oldest first: method, robot, H, success (no trajectories)."""
    return session.list_reproductions()


@router.get("/{r}", response_model=ReproductionPublic)
def read_reproduction(session: SessionDep, r: int = Index) -> dict[str, Any]:
    """Reproduction ``r`` with its trajectory, as the POST that made it answered."""
    return session.reproduction(r)
