"""End to end in headless Chromium: landing page -> Start -> the studio's session, a mouse drag of the hand
records a demonstration; nothing is fetched from outside this machine and the console stays clean."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import urlsplit

import numpy as np
import pytest
import uvicorn
from browser import launch, mouse_drag, open_page, screen_point
from fastapi import FastAPI
from test_session import toy_rollout

from studio.api.security import SecurityMiddleware, Settings
from studio.session.manager import SessionManager
from studio.store.folder import Store
from studio.ui import app_shell, gate
from studio.ui.studio import StudioUI
from studio.ui.teach import HAND_GIZMO

if TYPE_CHECKING:
    from playwright.sync_api import Browser


@pytest.fixture(scope="module")
def chromium() -> Iterator[Browser]:
    with launch() as browser:
        yield browser


@pytest.fixture(scope="module")
def studio(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, StudioUI]]:
    """The API app's two doors as ``studio serve`` mounts them: landing page and gate on one port."""
    manager = SessionManager(
        Store(tmp_path_factory.mktemp("sessions")), recording=False, rollout=toy_rollout()
    )
    server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, server)
    ui.start()
    app = FastAPI()
    app.include_router(app_shell.landing_router(gate.studio_url))
    app.include_router(gate.router(lambda: ui))
    config = uvicorn.Config(
        SecurityMiddleware(app, Settings(port=0)),
        host="127.0.0.1",
        port=0,
        log_level="warning",
        lifespan="off",
    )
    http = uvicorn.Server(config)
    thread = threading.Thread(target=http.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while not http.started and time.monotonic() < deadline:
        time.sleep(0.02)
    assert http.started, "uvicorn did not start"
    port = http.servers[0].sockets[0].getsockname()[1]
    yield f"http://127.0.0.1:{port}", ui
    http.should_exit = True
    thread.join(timeout=5.0)
    ui.close()
    server.stop()
    manager.close()


def test_start_then_drag_the_hand_records_a_demonstration(
    chromium: Browser, studio: tuple[str, StudioUI], tmp_path: Path
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        page.goto(address + "/")
        started = time.perf_counter()
        page.get_by_role("link", name="Start").click()
        page.wait_for_url(f"{address}/viser/s/*/", timeout=10_000)
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=20_000)
        interactive = time.perf_counter() - started
        session = ui.manager.get(urlsplit(page.url).path.rstrip("/").split("/")[-1])
        page.wait_for_timeout(500)  # the camera message that follows the first render
        client = next(c for c in ui.server.get_clients().values() if c.camera.image_width == 1280)
        canvas = page.locator("canvas").first.bounding_box()
        assert canvas is not None
        t0 = time.perf_counter()
        hand = np.asarray(session.recording_state()["hand"])
        grab = hand + (0.0, 0.0, 0.6 * HAND_GIZMO)  # on the gizmo's z arrow
        mouse_drag(
            page,
            screen_point(client.camera, grab, canvas),
            screen_point(client.camera, grab - (0.0, 0.0, 0.06), canvas),
            steps=20,
        )
        deadline = time.monotonic() + 10.0
        while not session.demonstrations and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        page.wait_for_timeout(300)
        page.screenshot(path=str(tmp_path / "studio.png"))
        print(
            f"\nStart click to interactive studio: {interactive:.2f} s; drag {time.perf_counter() - t0:.2f} s"
        )
    assert len(session.demonstrations) == 1
    demo = session.demonstrations[0]
    assert demo.meta["source"] == "kinesthetic" and demo.t.size > 20
    assert demo.hand_path[-1, 2] < hand[2] - 0.02  # the mouse pulled the hand down
    assert (tmp_path / "studio.png").stat().st_size > 10_000
    assert log.external_requests() == []
    assert log.console_errors == [] and log.page_errors == []
    assert any(url.startswith(address.replace("http", "ws") + "/viser/s/") for url in log.requests)


def test_a_reload_returns_to_the_same_session_and_watch_is_read_only(
    chromium: Browser, studio: tuple[str, StudioUI]
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        page.goto(address + "/viser/")
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=20_000)
        first = page.url
        page.reload()
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=20_000)
        assert page.url == first
        session_id = urlsplit(first).path.rstrip("/").split("/")[-1]
        assert page.get_by_text(f"Session {session_id}").count() >= 1
        page.goto(f"{address}/viser/?session={session_id}&watch=1")
        page.get_by_text("Watching a session, read-only").wait_for(state="visible", timeout=20_000)
        key = ui.manager.watch_key(session_id)
        assert urlsplit(page.url).path == f"/viser/w/{key}/" and session_id not in page.url
        assert page.get_by_text("Record", exact=True).count() == 0
        assert page.get_by_text(session_id).count() == 0  # the id, which commands the session, stays hidden
        assert page.request.get(f"{address}/viser/w/{'0' * 24}/").status == 404
    assert log.external_requests() == []
    assert log.console_errors == [] and log.page_errors == []
