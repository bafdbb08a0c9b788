"""Demonstrations of a session: scripted (auto), uploaded, listed, read, deleted."""

from typing import Any

from fastapi import APIRouter, Path, Response

from studio.api.deps import SessionDep
from studio.api.schemas import AutoDemonstrationsIn, DemonstrationIn
from studio.api.teaching_schemas import CheckedDemonstrationPublic, DemonstrationUpdate

router = APIRouter(prefix="/sessions/{session_id}/demonstrations", tags=["demonstrations"])
Index = Path(ge=0, le=10**9, description="demonstration index")


@router.post("/auto", response_model=list[CheckedDemonstrationPublic], status_code=201)
def auto_demonstrate(body: AutoDemonstrationsIn, session: SessionDep) -> list[dict[str, Any]]:
    """Show me: ``count`` demonstrations of the session's task by its scripted teacher, each checked."""
    return session.auto_demonstrate(body.count, body.seed)


@router.post("", response_model=CheckedDemonstrationPublic, status_code=201)
def upload_demonstration(body: DemonstrationIn, session: SessionDep) -> dict[str, Any]:
    """Add a demonstration given as arrays (joint names of the session's arm in any order)."""
    payload = body.model_dump()
    payload["objects"] = {name: obj["position"] for name, obj in payload["objects"].items()}
    return session.upload_demonstration(payload)


@router.get("", response_model=list[CheckedDemonstrationPublic])
def list_demonstrations(session: SessionDep) -> list[dict[str, Any]]:
    """Every demonstration with its hand path."""
    return session.list_demonstrations()


@router.get("/{k}", response_model=CheckedDemonstrationPublic)
def read_demonstration(session: SessionDep, k: int = Index) -> dict[str, Any]:
    """Demonstration ``k`` with its times, joint angles, hand path and hand command."""
    return session.demonstration(k)


@router.delete("/{k}", status_code=204, response_class=Response)
def delete_demonstration(session: SessionDep, k: int = Index) -> Response:
    """Remove demonstration ``k``."""
    session.delete_demonstration(k)
    return Response(status_code=204)


@router.patch("/{k}", response_model=CheckedDemonstrationPublic)
def keep_demonstration(body: DemonstrationUpdate, session: SessionDep, k: int = Index) -> dict[str, Any]:
    """Keep demonstration ``k`` for training whatever its check (or leave it out; null: as checked)."""
    return session.keep_demonstration(k, body.keep)


@router.post("/{k}/restore", response_model=CheckedDemonstrationPublic)
def restore_demonstration(session: SessionDep, k: int = Index) -> dict[str, Any]:
    """Undo the deletion of demonstration ``k``."""
    return session.restore_demonstration(k)
