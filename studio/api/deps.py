"""Dependencies of the routes, as ``Annotated`` aliases: the settings, the session manager and a session
the caller may have (:func:`studio.api.owners.check_access`: with a token, its owner's key or, to read, its
watch key).

They are ``async def``: each only reads the app state or takes the manager's lock for a dictionary look-up, so
they run on the event loop. A plain ``def`` dependency is sent to the thread pool, one hand-off per dependency
per request (measured with one client on 2 cores: ``GET /api/sessions/{id}`` p50 1.3 ms -> 1.15 ms).
"""

from __future__ import annotations

from typing import Annotated

import anyio.to_thread
from fastapi import Depends, Request

from studio.api.owners import check_access
from studio.api.security import Settings
from studio.session.manager import SessionManager
from studio.session.session import Session


async def get_settings(request: Request) -> Settings:
    """The settings the app was created with."""
    return request.app.state.settings


async def get_manager(request: Request) -> SessionManager:
    """The app's session manager (created by the lifespan)."""
    return request.app.state.manager


ManagerDep = Annotated[SessionManager, Depends(get_manager)]
SettingsDep = Annotated[Settings, Depends(get_settings)]


async def get_session_id(session_id: str, request: Request) -> str:
    """The id in the path, of a session the caller may have (404 unknown, 403 another client's). It reads
    the app state itself: each sub-dependency costs FastAPI a resolution step on every request."""
    state = request.app.state
    check_access(state.settings, state.manager, session_id, request.method, request.headers, request.cookies)
    return session_id


SessionIdDep = Annotated[str, Depends(get_session_id)]


async def get_session(session_id: SessionIdDep, request: Request) -> Session:
    """The session named in the path, opened (404 unknown, 403 another client's, 409 damaged). An open
    session comes from the event loop; one closed while idle is read from disk in a worker thread, so the
    other clients' reads do not wait for it."""
    manager: SessionManager = request.app.state.manager
    session = manager.opened(session_id)
    if session is None:
        session = await anyio.to_thread.run_sync(manager.get, session_id)
    return session


SessionDep = Annotated[Session, Depends(get_session)]
