"""GET /api/health."""

import json
import time

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse

from studio import __version__
from studio.api.schemas import HealthPublic
from studio.resources import missing_resources

router = APIRouter(tags=["health"])
RECHECK_SECONDS = 5.0
"""How long a look at the installation's folders stands: the one answer that touches the disk stays off
the request path of a busy server (a look costs several ``stat`` calls and an import-system look-up)."""
_OK = json.dumps({"status": "ok", "version": __version__}, separators=(",", ":")).encode()


def _missing(request: Request) -> dict[str, str]:
    """:func:`studio.resources.missing_resources`, looked at again after :data:`RECHECK_SECONDS`."""
    looked: tuple[float, dict[str, str]] | None = getattr(request.app.state, "resources_looked", None)
    if looked is None or time.monotonic() - looked[0] > RECHECK_SECONDS:
        looked = (time.monotonic(), missing_resources())
        request.app.state.resources_looked = looked
    return looked[1]


@router.get(
    "/health",
    response_model=HealthPublic,
    responses={
        500: {
            "description": "the installation lacks files it ships with (robot models, landing page): "
            '`{"status": "broken", "version": ..., "missing": {folder: message}}`'
        }
    },
)
async def health(request: Request) -> Response:
    """The server answers: ``{"status": "ok", "version": ...}``; a broken installation answers 500 with
    the missing folders and what to do (looked at again every few seconds)."""
    missing = _missing(request)
    if missing:
        return JSONResponse({"status": "broken", "version": __version__, "missing": missing}, status_code=500)
    return Response(_OK, media_type="application/json")
