"""Dependencies of the routes, as ``Annotated`` aliases: the settings, the session manager and a session."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from studio.api.security import Settings
from studio.session import Session, SessionManager


def get_settings(request: Request) -> Settings:
    """The settings the app was created with."""
    return request.app.state.settings


def get_manager(request: Request) -> SessionManager:
    """The app's session manager (created by the lifespan)."""
    return request.app.state.manager


ManagerDep = Annotated[SessionManager, Depends(get_manager)]
SettingsDep = Annotated[Settings, Depends(get_settings)]


def get_session(session_id: str, manager: ManagerDep) -> Session:
    """The session named in the path (404 for an unknown or malformed id)."""
    return manager.get(session_id)


SessionDep = Annotated[Session, Depends(get_session)]
