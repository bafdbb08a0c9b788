"""GET /api/health."""

from fastapi import APIRouter

from studio import __version__
from studio.api.schemas import HealthPublic

router = APIRouter(tags=["health"])


@router.get("/health", response_model=HealthPublic)
async def health() -> dict[str, str]:
    """The server answers: ``{"status": "ok", "version": ...}``."""
    return {"status": "ok", "version": __version__}
