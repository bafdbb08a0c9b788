"""The FastAPI application of the studio: routers per resource, error handlers, the security guard.

``create_app(settings)`` builds the app; its lifespan takes the sessions folder's lock (one server per
folder), opens the :class:`~studio.session.manager.SessionManager` on ``settings.sessions`` (reading what
the listing needs) and, on shutdown, stops running jobs (reported ``interrupted``) and closes the Rerun
recordings. Long commands run in their own bounded pool (:mod:`studio.api.commands`). A 405 (and an
``OPTIONS``, answered 204) lists in ``Allow`` every method of the address, from all the routes that share
it. While the app runs, BLAS uses one thread: sessions already run in parallel threads, and BLAS's own
threads on top oversubscribe the cores (measured on 2 cores: one GMM training took 0.5-1.5 s instead of
0.06 s).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match
from threadpoolctl import threadpool_limits

from studio import __version__
from studio.api.commands import CommandPool
from studio.api.docs import mount_docs
from studio.api.errors import bad_field, describe
from studio.api.openapi import install_openapi
from studio.api.routes import ROUTERS
from studio.api.security import SecurityMiddleware, Settings
from studio.exceptions import Conflict, InvalidInput, ModelError, NotFound, ResourceMissing, StudioError
from studio.session.manager import SessionManager, folder_lock
from studio.ui import app_shell, gate
from studio.ui.studio import StudioUI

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
    errors = exc.errors()
    body = {"detail": describe(errors, operation, openapi), "field": bad_field(errors, operation, openapi)}
    return JSONResponse(body, status_code=422)


def _studio_error(status: int) -> Callable[[Request, Exception], Awaitable[JSONResponse]]:
    async def handler(request: Request, exc: Exception) -> JSONResponse:
        field = getattr(exc, "field", None)
        body: dict[str, Any] = {"detail": str(exc)}
        if field:
            body["field"] = field
        return JSONResponse(body, status_code=status)

    return handler


METHODS = ("DELETE", "GET", "HEAD", "PATCH", "POST", "PUT")


def allowed_methods(request: Request) -> list[str]:
    """Every method some route serves at the request's address, OPTIONS included (each method is tried
    on every route: a full match serves it)."""
    routes = request.app.router.routes
    served = {
        method
        for method in METHODS
        if any(route.matches({**request.scope, "method": method})[0] == Match.FULL for route in routes)
    }
    return sorted(served | {"OPTIONS"})


async def _http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, StarletteHTTPException)
    if exc.status_code != 405:
        return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers)
    allow = {"allow": ", ".join(allowed_methods(request))}
    if request.method == "OPTIONS":
        return Response(status_code=204, headers=allow)
    return JSONResponse(
        {"detail": f"{request.method} is not allowed here; allowed: {allow['allow']}"},
        status_code=405,
        headers=allow,
    )


def create_app(
    settings: Settings | None = None,
    *,
    recording: bool = True,
    rollout: Any = None,
    lock_folder: bool = True,
) -> FastAPI:
    """The studio's ASGI app, wrapped in :class:`~studio.api.security.SecurityMiddleware`.

    Parameters
    ----------
    settings : Settings, optional
        Served address, sessions directory, token, body caps (default :class:`Settings()`).
    recording : bool, default True
        Keep a Rerun recording per session.
    rollout : object, optional
        Provider of ``reproduce_ds`` / ``relearning_problem`` (default :mod:`studio.arm.rollout`, lazily).
    lock_folder : bool, default True
        Take the sessions folder's lock for the app's lifetime (``studio serve`` takes it itself, first).
    """
    settings = settings if settings is not None else Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        lock = folder_lock(settings.sessions) if lock_folder else None
        try:
            with threadpool_limits(limits=1, user_api="blas"):
                app.state.commands = CommandPool()
                app.state.manager = SessionManager(settings.sessions, recording, rollout=rollout)
                # The 3-D studio: viser on an internal loopback port, reached only through the gate's
                # relay, which sits behind the same security middleware as the API (studio/ui/gate.py).
                viser_server = app_shell.start_viser("127.0.0.1", settings.viser_port)
                app.state.studio_ui = StudioUI(app.state.manager, viser_server, token=settings.token)
                app.state.studio_ui.start()
                try:
                    yield
                finally:
                    app.state.studio_ui.close()
                    viser_server.stop()
                    app.state.manager.close()
        finally:
            if lock is not None:
                lock.release()

    app = FastAPI(
        title="RbD Studio",
        version=__version__,
        summary="Robot programming by demonstration (Guenter, EPFL 2009): sessions, demonstrations, "
        "learning, reproduction and relearning.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        generate_unique_id_function=lambda route: route.name,  # operationId: create_session, train, ...
    )
    mount_docs(app)
    install_openapi(app)
    app.state.settings = settings
    for router in ROUTERS:
        app.include_router(router, prefix="/api")
    app.include_router(app_shell.landing_router(gate.studio_url))  # / -> Start -> /studio -> /viser/
    app.include_router(gate.router(lambda: app.state.studio_ui))
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    for kind, status in _STATUS:
        app.add_exception_handler(kind, _studio_error(status))
    app.add_middleware(SecurityMiddleware, settings=settings)
    return app
