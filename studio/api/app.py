"""The FastAPI application of the studio: routers per resource, error handlers, the security guard.

``create_app(settings)`` builds the app; its lifespan opens the
:class:`~studio.session.manager.SessionManager` on ``settings.sessions`` (loading every session) and, on
shutdown, stops running jobs (reported ``interrupted``) and closes the Rerun recordings. While the app
runs, BLAS uses one thread: sessions already run in parallel threads, and BLAS's own threads on top
oversubscribe the cores (measured on 2 cores: one GMM training took 0.5-1.5 s instead of 0.06 s).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from threadpoolctl import threadpool_limits

from studio import __version__
from studio.api.docs import mount_docs
from studio.api.errors import describe
from studio.api.routes import ROUTERS
from studio.api.security import SecurityMiddleware, Settings
from studio.exceptions import Conflict, InvalidInput, ModelError, NotFound, ResourceMissing, StudioError
from studio.session.manager import SessionManager
from studio.ui import app_shell, gate
from studio.ui.studio import StudioUI

ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    404: {"description": "unknown session, demonstration or job"},
    409: {"description": "conflicts with the session's state (a job or a recording is running)"},
    422: {"description": "a field is out of range, malformed or inconsistent; detail names it"},
}
_STATUS: tuple[tuple[type[StudioError], int], ...] = (
    (NotFound, 404),
    (Conflict, 409),
    (ModelError, 409),
    (InvalidInput, 422),
    (ResourceMissing, 500),
    (StudioError, 501),
)


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    openapi = request.app.openapi()
    template = getattr(request.scope.get("route"), "path", None)
    operation = None
    if template is not None:  # the route's path is the router's; the mount's prefix comes from the URL
        segments = request.url.path.rstrip("/").split("/")
        prefix = "/".join(segments[: len(segments) - len(template.rstrip("/").split("/")) + 1])
        operation = openapi.get("paths", {}).get(prefix + template, {}).get(request.method.lower())
    return JSONResponse({"detail": describe(exc.errors(), operation, openapi)}, status_code=422)


def _studio_error(status: int) -> Callable[[Request, Exception], Awaitable[JSONResponse]]:
    async def handler(request: Request, exc: Exception) -> JSONResponse:
        field = getattr(exc, "field", None)
        body: dict[str, Any] = {"detail": str(exc)}
        if field:
            body["field"] = field
        return JSONResponse(body, status_code=status)

    return handler


def create_app(settings: Settings | None = None, *, recording: bool = True, rollout: Any = None) -> FastAPI:
    """The studio's ASGI app, wrapped in :class:`~studio.api.security.SecurityMiddleware`.

    Parameters
    ----------
    settings : Settings, optional
        Served address, sessions directory, token, body caps (default :class:`Settings()`).
    recording : bool, default True
        Keep a Rerun recording per session.
    rollout : object, optional
        Provider of ``reproduce_ds`` / ``relearning_problem`` (default :mod:`studio.arm.rollout`, lazily).
    """
    settings = settings if settings is not None else Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        with threadpool_limits(limits=1, user_api="blas"):
            app.state.manager = SessionManager(settings.sessions, recording, rollout=rollout)
            # The 3-D studio: viser on an internal loopback port, reached only through the gate's relay,
            # which sits behind the same security middleware as the API (studio/ui/gate.py).
            viser_server = app_shell.start_viser("127.0.0.1", settings.viser_port)
            app.state.studio_ui = StudioUI(app.state.manager, viser_server, token=settings.token)
            app.state.studio_ui.start()
            try:
                yield
            finally:
                app.state.studio_ui.close()
                viser_server.stop()
                app.state.manager.close()

    app = FastAPI(
        title="RbD Studio",
        version=__version__,
        summary="Robot programming by demonstration (Guenter, EPFL 2009): sessions, demonstrations, "
        "learning, reproduction and relearning.",
        lifespan=lifespan,
        responses=ERROR_RESPONSES,
        docs_url=None,
        redoc_url=None,
    )
    mount_docs(app)
    app.state.settings = settings
    for router in ROUTERS:
        app.include_router(router, prefix="/api")
    app.include_router(app_shell.landing_router(gate.studio_url))  # / -> Start -> /studio -> /viser/
    app.include_router(gate.router(lambda: app.state.studio_ui))
    app.add_exception_handler(RequestValidationError, _validation_error)
    for kind, status in _STATUS:
        app.add_exception_handler(kind, _studio_error(status))
    app.add_middleware(SecurityMiddleware, settings=settings)
    return app
