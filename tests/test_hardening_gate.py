"""Hardening of the gate to the 3-D studio (issue 12): in token mode a browser reaches only the sessions
it owns (page and websocket), and a websocket naming no session is refused."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi import FastAPI, WebSocketDisconnect
from fastapi.testclient import TestClient

from studio.api.security import SecurityMiddleware, Settings
from studio.session.manager import SessionManager
from studio.store.folder import Store
from studio.ui import app_shell, gate
from studio.ui.studio import StudioUI

TOKEN = "classroom-token-42"
BASE = "http://127.0.0.1:8000"


@pytest.fixture
def guarded(tmp_path: Path) -> Iterator[tuple[SecurityMiddleware, StudioUI]]:
    manager = SessionManager(Store(tmp_path), recording=False)
    server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, server, token=TOKEN)
    ui.start()
    app = FastAPI()
    app.include_router(gate.router(lambda: ui))
    try:
        yield SecurityMiddleware(app, settings=Settings(token=TOKEN, port=0)), ui
    finally:
        ui.close()
        server.stop()
        manager.close()


def browser(app: SecurityMiddleware) -> TestClient:
    """A browser that has visited ``/?token=``: it holds the token cookie, and its own owner cookie."""
    client = TestClient(app, base_url=BASE)
    client.cookies.set("studio_token", TOKEN)
    return client


def test_a_browser_reaches_only_its_own_sessions(guarded: tuple[SecurityMiddleware, StudioUI]) -> None:
    app, ui = guarded
    alice, bob = browser(app), browser(app)
    start = alice.post("/viser/", headers={"origin": BASE}, follow_redirects=False)
    assert start.status_code == 303
    page = start.headers["location"]
    session_id = page.split("/")[3]
    assert alice.get(page).status_code == 200
    assert ui.manager.owner(session_id) is not None
    assert bob.get(page).status_code == 403
    assert bob.get(f"/viser/?session={session_id}&watch=1", follow_redirects=False).status_code == 403
    watch = f"/viser/w/{ui.manager.watch_key(session_id)}/"
    assert bob.get(watch).status_code == 200  # a watch link is for anyone with the token
    own_origin = {"origin": BASE}
    for client, url in ((bob, f"/viser/s/{session_id}"), (alice, "/viser")):
        with pytest.raises(WebSocketDisconnect):
            with client.websocket_connect(url, subprotocols=[gate.SUBPROTOCOL], headers=own_origin) as ws:
                ws.receive_bytes()
    sessions_before = len(ui.manager.list())
    again = alice.post("/viser/", headers={"origin": BASE}, follow_redirects=False)
    assert "set-cookie" not in again.headers  # the browser keeps its key for every session it makes
    assert ui.manager.owner(again.headers["location"].split("/")[3]) == ui.manager.owner(session_id)
    assert len(ui.manager.list()) == sessions_before + 1
