"""Downloads and uploads of whole sessions: the session archive and the Rerun recording."""

from typing import Any

from fastapi import APIRouter, Request, Response

from studio.api.commands import run_command
from studio.api.deps import ManagerDep, SessionDep
from studio.api.owners import new_owner_key, owner_of_key, presented_key
from studio.api.teaching_schemas import TeachingSessionPublic

router = APIRouter(prefix="/sessions", tags=["archive"])
_ZIP = {200: {"content": {"application/zip": {}}, "description": "a single-file session archive"}}
_RRD = {200: {"content": {"application/octet-stream": {}}, "description": "a Rerun .rrd file"}}


@router.post(
    "/import",
    response_model=TeachingSessionPublic,
    status_code=201,
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {"application/zip": {"schema": {"type": "string", "format": "binary"}}},
        }
    },
)
async def import_session(request: Request, manager: ManagerDep) -> dict[str, Any]:
    """Import an archive made by ``GET .../export`` as a new session (validated; nothing kept on failure);
    it belongs to the caller, as a created session does (``owner_key``)."""
    data = await request.body()
    key = presented_key(request.headers, request.cookies) or new_owner_key()
    session = await run_command(request, None, manager.import_archive, data, owner=owner_of_key(key))
    return {**session.summary(), "owner_key": key}


@router.get("/{session_id}/export", response_class=Response, responses=_ZIP)
def export_session(session: SessionDep, manager: ManagerDep) -> Response:
    """The session as one zip file (JSON + .npz; the recording is rebuilt, not carried)."""
    return Response(
        manager.export(session.id),
        media_type="application/zip",
        headers={"Content-Disposition": f'attachment; filename="session-{session.id}.zip"'},
    )


@router.get("/{session_id}/recording.rrd", response_class=Response, responses=_RRD)
def download_recording(session: SessionDep) -> Response:
    """The session's Rerun recording so far, complete (passes ``rerun rrd verify``)."""
    return Response(
        session.recording_snapshot(),
        media_type="application/octet-stream",
        headers={"Content-Disposition": f'attachment; filename="session-{session.id}.rrd"'},
    )
