"""GET /api/health."""

from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from studio import __version__
from studio.api.schemas import HealthPublic
from studio.resources import missing_resources

router = APIRouter(tags=["health"])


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
async def health() -> Any:
    """The server answers: ``{"status": "ok", "version": ...}``; a broken installation answers 500 with
    the missing folders and what to do."""
    missing = missing_resources()
    if missing:
        return JSONResponse({"status": "broken", "version": __version__, "missing": missing}, status_code=500)
    return {"status": "ok", "version": __version__}
