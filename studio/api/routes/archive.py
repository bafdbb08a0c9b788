"""Downloads and uploads of whole sessions: the session archive and the Rerun recording."""

from typing import Any

from fastapi import APIRouter, Request, Response
from starlette.concurrency import run_in_threadpool

from studio.api.deps import ManagerDep, SessionDep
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
    """Import an archive made by ``GET .../export`` as a new session (validated; nothing kept on failure)."""
    data = await request.body()
    session = await run_in_threadpool(manager.import_archive, data)
    return await run_in_threadpool(session.summary)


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
