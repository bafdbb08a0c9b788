"""The browser studio: every browser that connects to viser gets a view of a session.

:class:`StudioUI` builds each browser's scene and panel in ``on_client_connect`` (``client.scene`` and
``client.gui``: nothing is shared between browsers). Which session a browser shows comes from the page
address, relayed by :mod:`studio.ui.gate`: ``/viser/s/<id>/`` is the session ``<id>`` (a reload shows the
same one), ``/viser/s/<id>/watch/`` mirrors it read-only (an educator projects a learner's session), and a
connection without one gets a new session. The UI holds no state of its own: every control acts on the
:class:`~studio.session.session.Session`, and every view is redrawn from it and from its events.

Usage (the API app: routes at creation, the server in its lifespan)::

    app.include_router(app_shell.landing_router(gate.studio_url))       # Start -> /viser/
    app.include_router(gate.router(lambda: app.state.studio_ui))        # /viser/... behind the middleware
    # lifespan, after the SessionManager:
    server = app_shell.start_viser("127.0.0.1", 0)                      # internal port, loopback only
    app.state.studio_ui = StudioUI(manager, server, token=settings.token)
    app.state.studio_ui.start()
    ...  # on shutdown, before manager.close():
    app.state.studio_ui.close(); server.stop()
"""

from __future__ import annotations

import logging
import threading
from typing import Any

import viser

from studio.exceptions import NotFound
from studio.ui import gate
from studio.ui.live import SessionLive
from studio.ui.view import ClientView

_log = logging.getLogger(__name__)


class StudioUI:
    """The 3-D studio on a viser server, acting on the sessions of ``manager``.

    Parameters
    ----------
    manager : studio.session.manager.SessionManager
    server : viser.ViserServer
        Started with :func:`studio.ui.app_shell.start_viser`; for ``studio serve`` on ``127.0.0.1`` port 0,
        reached through :func:`studio.ui.gate.router`.
    token : str or None
        The studio's token. When set, viser's own port refuses every connection that did not come through
        the gate (which sits behind the API's token and Origin checks); without it, direct connections from
        viser's own page (or from no page at all, as tests make them) are accepted too.

    Attributes
    ----------
    secret : str
        Path prefix of the gate's relayed connections (never shown to browsers).
    lives : dict of str to SessionLive
        The live worker of every session shown in at least one browser.
    """

    def __init__(self, manager: Any, server: viser.ViserServer, *, token: str | None = None) -> None:
        self.manager, self.server, self.token = manager, server, token
        self.secret = gate.new_secret()
        self.lives: dict[str, SessionLive] = {}
        self._clients: dict[int, str] = {}
        self._lock = threading.Lock()
        self._started = False

    def start(self) -> None:
        """Guard viser's port and build a view for every browser that connects."""
        if self._started:
            return
        self._started = True
        gate.guard(self.server, self.secret, gated=self.token is not None)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    def _session_for(self, client: viser.ClientHandle) -> tuple[Any, bool]:
        path, _ = gate.connection_request(self.server, client.client_id)
        ref, how = gate.binding(path, self.secret)
        if ref is None:
            return self.manager.create(), False
        try:
            if how == "watch key":
                return self.manager.watched(ref), True
            return self.manager.get(ref), how == "watch"
        except NotFound:
            client.add_notification(
                "Session not found",
                "that session does not exist (any more); this is a new one",
                color="yellow",
            )
            return self.manager.create(), False

    def _live(self, session: Any) -> SessionLive:
        with self._lock:
            live = self.lives.get(session.id)
            if live is None:
                live = self.lives[session.id] = SessionLive(session)
            return live

    def _connect(self, client: viser.ClientHandle) -> None:
        try:
            session, watch = self._session_for(client)
            live = self._live(session)
            with self._lock:
                self._clients[client.client_id] = session.id
            live.attach(ClientView(client, session, live, watch, self.manager))
        except Exception as error:  # The browser gets a sentence, never a blank page.
            _log.exception("studio: building the view of client %s", client.client_id)
            client.add_notification(
                "The studio could not open", f"{type(error).__name__}: {error}", color="red"
            )

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session_id = self._clients.pop(client.client_id, None)
            live = self.lives.get(session_id or "")
            idle = live is not None and session_id not in self._clients.values()
            if idle:
                del self.lives[session_id]  # type: ignore[arg-type]
        if live is not None:
            live.detach_client(client.client_id)
            if idle:
                live.close()

    def views(self, session_id: str) -> list[ClientView]:
        """The browsers now showing ``session_id``."""
        live = self.lives.get(session_id)
        return [] if live is None else list(live.views)  # type: ignore[arg-type]

    def close(self) -> None:
        """Stop every session's live worker (the sessions themselves stay with the manager)."""
        with self._lock:
            lives, self.lives = list(self.lives.values()), {}
            self._clients.clear()
        for live in lives:
            live.close()
