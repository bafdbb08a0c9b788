"""Demonstrations of a session: scripted (auto), uploaded (JSON arrays, CSV, a ``studio teach`` folder
zipped), listed, read (JSON or CSV), deleted."""

from typing import Any

from fastapi import APIRouter, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from studio.api.answers import without_waiting
from studio.api.commands import run_command
from studio.api.deps import SessionDep
from studio.api.schemas import AutoDemonstrationsIn, DemonstrationIn
from studio.api.teaching_schemas import CheckedDemonstrationPublic, DemonstrationUpdate
from studio.demos.demonstration import Demonstration
from studio.demos.files import CSV_MEDIA_TYPE, demonstration_from_csv, demonstration_to_csv
from studio.demos.folder import demonstrations_from_zip
from studio.exceptions import InvalidInput, NotFound
from studio.session.session import Session

router = APIRouter(prefix="/sessions/{session_id}/demonstrations", tags=["demonstrations"])
Index = Path(ge=0, le=10**9, description="demonstration index")
Keep = Query(None, description="train on it whatever its check; absent: as checked")
_CSV = {200: {"content": {CSV_MEDIA_TYPE: {}}, "description": "the demonstration, one row per sample"}}


def _body(media_type: str, example: str | None = None) -> dict[str, Any]:
    schema: dict[str, Any] = {"type": "string"} if example else {"type": "string", "format": "binary"}
    content: dict[str, Any] = {"schema": schema} | ({"example": example} if example else {})
    return {"requestBody": {"required": True, "content": {media_type: content}}}


_CSV_EXAMPLE = (
    '# {"arm": "right", "meta": {"source": "upload"}, "robot": "hoap3", "schema_version": 1}\n'
    "t,joint_angles.RARM_JOINT0,...,gripper,objects.box.x,objects.box.y,objects.box.z\n0.0,0.1,...\n"
)


@router.post("/auto", response_model=list[CheckedDemonstrationPublic], status_code=201)
async def auto_demonstrate(
    body: AutoDemonstrationsIn, session: SessionDep, request: Request
) -> list[dict[str, Any]]:
    """Show me: ``count`` demonstrations of the session's task by its scripted teacher, each checked."""
    return await run_command(request, session, session.auto_demonstrate, body.count, body.seed)


@router.post("", response_model=CheckedDemonstrationPublic, status_code=201)
async def upload_demonstration(
    body: DemonstrationIn, session: SessionDep, request: Request
) -> dict[str, Any]:
    """Add a demonstration given as arrays (joint names of the session's arm in any order)."""
    payload = body.model_dump()
    payload["objects"] = {name: obj["position"] for name, obj in payload["objects"].items()}
    return await run_command(request, session, session.upload_demonstration, payload)


@router.post(
    "/csv",
    response_model=CheckedDemonstrationPublic,
    status_code=201,
    openapi_extra=_body(CSV_MEDIA_TYPE, _CSV_EXAMPLE),
)
async def upload_csv(request: Request, session: SessionDep, keep: bool | None = Keep) -> dict[str, Any]:
    """Add a demonstration given as the CSV of ``GET .../demonstrations/{k}.csv`` (every array and its meta
    kept; of the session's robot and arm)."""
    try:
        text = (await request.body()).decode("utf-8")
    except UnicodeDecodeError as error:
        raise InvalidInput(f"csv: not UTF-8 text ({error})", field="csv") from None
    demo = await run_in_threadpool(demonstration_from_csv, text)
    return await run_command(request, session, session.import_demonstration, demo, keep)


@router.post(
    "/import",
    response_model=list[CheckedDemonstrationPublic],
    status_code=201,
    openapi_extra=_body("application/zip"),
)
async def import_folder(
    request: Request, session: SessionDep, keep: bool | None = Keep
) -> list[dict[str, Any]]:
    """Add every demonstration of a ``studio teach`` folder sent as a zip of its ``.npz`` + ``.json``
    files, in the order of their names (all checked before any is added)."""
    demos = await run_in_threadpool(demonstrations_from_zip, await request.body())
    return await run_command(request, session, _import_all, session, demos, keep)


def _import_all(session: Session, demos: list[Demonstration], keep: bool | None) -> list[dict[str, Any]]:
    for demo in demos:
        if (demo.robot, demo.arm) != (session.robot, session.arm):
            raise InvalidInput(
                f"robot: the folder holds demonstrations of {demo.robot} {demo.arm}, the session is of "
                f"{session.robot} {session.arm}",
                field="robot",
            )
    return [session.import_demonstration(demo, keep) for demo in demos]


@router.get("", response_model=list[CheckedDemonstrationPublic])
async def list_demonstrations(session: SessionDep) -> list[dict[str, Any]]:
    """Every demonstration with its hand path."""
    return await without_waiting(session, session.list_demonstrations)


@router.get("/{k}.csv", response_class=Response, responses=_CSV)
def read_csv(session: SessionDep, k: int = Index) -> Response:
    """Demonstration ``k`` as CSV: a ``#`` line with robot, arm and meta (JSON), a header (``t``,
    ``joint_angles.<joint>``, ``joint_velocities.<joint>``, ``hand_path.x|y|z``, ``gripper``,
    ``objects.<name>.x|y|z``), one row per sample; reading it back gives the same arrays."""
    demo = session.demonstrations.get(k)
    if demo is None:
        raise NotFound(f"demonstration {k} not found; demonstrations: {sorted(session.demonstrations)}")
    return Response(
        demonstration_to_csv(demo),
        media_type=CSV_MEDIA_TYPE,
        headers={"Content-Disposition": f'attachment; filename="session-{session.id}-demonstration-{k}.csv"'},
    )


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
