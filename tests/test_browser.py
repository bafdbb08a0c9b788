"""End to end in headless Chromium: the landing page, its Start button, and the 3-D studio with HOAP-3."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest
import uvicorn
import viser
from browser import launch, mouse_drag, open_page, screen_point
from fastapi import FastAPI
from fastapi.testclient import TestClient

from studio.ui import app_shell, render

if TYPE_CHECKING:
    from playwright.sync_api import Browser

HOAP3 = Path(__file__).resolve().parent.parent / "robots" / "hoap3" / "scene.xml"
READY_LABEL = "Record a demonstration"


@pytest.fixture(scope="module")
def chromium() -> Iterator[Browser]:
    with launch() as browser:
        yield browser


@pytest.fixture(scope="module")
def studio() -> Iterator[viser.ViserServer]:
    server = app_shell.start_viser("127.0.0.1", 0)
    server.gui.add_button(READY_LABEL)  # visible once the page is connected and has applied the GUI
    if HOAP3.exists():
        from studio.sim.robot import load_robot

        render.RobotView(server, load_robot("hoap3").mj_model)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def landing(studio: viser.ViserServer) -> Iterator[str]:
    app = FastAPI()
    app.include_router(
        app_shell.landing_router(lambda request: app_shell.viser_url(request, studio.get_port()))
    )
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="off")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.02)
    assert server.started, "uvicorn did not start"
    port = server.servers[0].sockets[0].getsockname()[1]
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=5.0)


def test_landing_page_start_opens_the_studio(
    chromium: Browser, landing: str, studio: viser.ViserServer, tmp_path: Path
) -> None:
    with open_page(chromium) as (page, log):
        page.goto(landing + "/")
        assert page.locator("h1").inner_text() == "RbD Studio"
        assert page.get_by_role("link", name="API documentation").get_attribute("href") == "/docs"
        assert page.get_by_role("link", name="Guided lesson").get_attribute("href") == "/lesson"
        started = time.perf_counter()
        page.get_by_role("link", name="Start").click()
        page.wait_for_url(f"http://127.0.0.1:{studio.get_port()}/**", timeout=10_000)
        page.get_by_text(READY_LABEL).wait_for(state="visible", timeout=15_000)
        interactive = time.perf_counter() - started
        assert page.get_by_text("Connecting...").count() == 0
        assert page.locator("canvas").count() >= 1
        assert len(studio.get_clients()) >= 1
        page.screenshot(path=str(tmp_path / "studio.png"))
        print(
            f"\nStart click to interactive studio: {interactive:.2f} s; screenshot {tmp_path / 'studio.png'}"
        )
    assert (tmp_path / "studio.png").stat().st_size > 10_000
    assert log.external_requests() == []
    assert log.console_errors == [] and log.page_errors == []
    assert any(url.startswith("ws://127.0.0.1") for url in log.requests)  # the studio's websocket


def test_lesson_page_is_offline_and_links_back(chromium: Browser, landing: str) -> None:
    with open_page(chromium) as (page, log):
        page.goto(landing + "/lesson")
        assert "guided lesson" in page.locator("h1").inner_text().lower()
        for step in ("Teach the box task", "Move the box", "Add an obstacle", "Relearn", "Compare methods"):
            assert page.get_by_role("heading", name=step).count() == 1
        styles = page.evaluate("getComputedStyle(document.querySelector('.start')).backgroundColor")
        assert styles == "rgb(31, 119, 180)"  # the style sheet was served
    assert log.external_requests() == []
    assert log.console_errors == [] and log.page_errors == []


def test_the_mouse_clicks_a_node_and_drags_a_gizmo(chromium: Browser, studio: viser.ViserServer) -> None:
    events: list[tuple[str, float]] = []
    clicks: list[int] = []
    target = studio.scene.add_box(
        "/click_me", color=(200, 0, 0), dimensions=(0.04,) * 3, position=(0.25, 0.15, 0.33)
    )
    target.on_click(lambda event: clicks.append(event.client_id))
    origin, scale = (0.25, -0.15, 0.4), 0.15
    gizmo = studio.scene.add_transform_controls(
        "/gizmo", scale=scale, position=origin, disable_rotations=True
    )
    gizmo.on_update(lambda event: events.append((event.phase, float(event.target.position[0]))))
    with open_page(chromium) as (page, log):
        page.goto(f"http://127.0.0.1:{studio.get_port()}/")
        page.get_by_text(READY_LABEL).wait_for(state="visible", timeout=15_000)
        page.wait_for_timeout(500)  # the camera message that follows the first render
        camera = next(c for c in studio.get_clients().values() if c.camera.image_width == 1280).camera
        canvas = page.locator("canvas").first.bounding_box()
        assert canvas is not None
        page.mouse.click(*screen_point(camera, target.position, canvas))
        grab = np.add(origin, (0.6 * scale, 0.0, 0.0))  # on the gizmo's x arrow
        mouse_drag(
            page, screen_point(camera, grab, canvas), screen_point(camera, grab + (0.1, 0.0, 0.0), canvas)
        )
        page.wait_for_timeout(300)
    target.remove()
    gizmo.remove()
    assert len(clicks) == 1
    phases = [phase for phase, _ in events]
    assert phases[0] == "start" and phases[-1] == "end" and phases.count("update") >= 5
    assert events[-1][1] == pytest.approx(origin[0] + 0.1, abs=0.02)  # dragged 10 cm along x
    assert log.console_errors == [] and log.page_errors == []


def _client() -> TestClient:
    app = FastAPI()
    app.include_router(app_shell.landing_router(lambda request: app_shell.viser_url(request, 8081)))
    return TestClient(app, base_url="http://127.0.0.1:8000")


def test_landing_routes_without_a_browser() -> None:
    client = _client()
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert 'href="/studio"' in page.text and 'href="/docs"' in page.text and 'href="/lesson"' in page.text
    assert client.get("/lesson").status_code == 200
    assert client.get("/assets/style.css").headers["content-type"].startswith("text/css")
    redirect = client.get("/studio?token=abc", follow_redirects=False)
    assert redirect.status_code == 307 and redirect.headers["location"] == "http://127.0.0.1:8081/?token=abc"
    assert client.get("/api/studio-url").json() == {"url": "http://127.0.0.1:8081/"}
    assert (
        client.get("/api/studio-url", headers={"host": "localhost:8000"})
        .json()["url"]
        .startswith("http://localhost:8081/")
    )
    missing = client.get("/assets/nothing.js")
    assert missing.status_code == 404 and "style.css" in missing.json()["detail"]
    assert client.get("/assets/..%2Fpyproject.toml").status_code == 404


def test_assets_reference_nothing_outside() -> None:
    for path in app_shell.ASSETS.iterdir():
        text = path.read_text()
        assert re.findall(r"(?:https?:)?//[a-z0-9.-]+\.[a-z]{2,}", text) == [], path.name
        assert "@import" not in text and "@font-face" not in text, path.name
