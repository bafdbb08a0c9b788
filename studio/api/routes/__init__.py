"""One router per resource of the HTTP API (docs/api.md), gathered in :data:`ROUTERS` (order matters: fixed
paths such as ``/sessions/import`` come before ``/sessions/{session_id}``)."""

from studio.api.routes import (
    admin,
    archive,
    demonstrations,
    health,
    model,
    practice,
    recording,
    relearning,
    reproductions,
    robots,
    scene,
    sessions,
    tasks,
)

ROUTERS = (
    health.router,
    admin.router,
    robots.router,
    tasks.router,
    archive.router,
    sessions.router,
    scene.router,
    demonstrations.router,
    recording.router,
    model.router,
    reproductions.router,
    relearning.router,
    practice.router,
)
