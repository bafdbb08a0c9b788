"""One router per resource of the HTTP API (docs/api.md), gathered in :data:`ROUTERS`. A request is matched
against the routes in this order, about 10 us a route, so the most read come first: the health check, then
the session reads. (A path that matches two routes fully, e.g. ``/sessions/import``, goes to the first:
none does now, as ``/sessions/import`` is POST only and ``/sessions/{session_id}`` GET, PATCH, DELETE.)"""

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
    sessions.router,
    admin.router,
    robots.router,
    tasks.router,
    archive.router,
    scene.router,
    demonstrations.router,
    recording.router,
    model.router,
    reproductions.router,
    relearning.router,
    practice.router,
)
