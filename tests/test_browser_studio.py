"""End to end in headless Chromium: landing page -> Start -> the studio's session, a mouse drag of the hand
records a demonstration; nothing is fetched from outside this machine and the console stays clean."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import urlsplit

import numpy as np
import pytest
import uvicorn
from browser import launch, mouse_drag, open_page, screen_point
from fastapi import FastAPI
from test_session import toy_rollout

from studio.api.security import SecurityMiddleware, Settings
from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.sim.robot import load_robot
from studio.store.folder import Store
from studio.tasks import get_task
from studio.ui import app_shell, gate
from studio.ui.camera import VIEWS
from studio.ui.panels import TRIALS_DRAWN
from studio.ui.pointer import DROP_HEIGHT
from studio.ui.studio import StudioUI
from studio.ui.view import ClientView

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page


@pytest.fixture(scope="module")
def chromium() -> Iterator[Browser]:
    with launch() as browser:
        yield browser


@contextmanager
def serve(manager: SessionManager) -> Iterator[tuple[str, StudioUI]]:
    """The API app's two doors as ``studio serve`` mounts them: landing page and gate on one port."""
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
    deadline = time.monotonic() + 30.0
    while not http.started and time.monotonic() < deadline:
        time.sleep(0.02)
    assert http.started, "uvicorn did not start"
    port = http.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}", ui
    finally:
        http.should_exit = True
        thread.join(timeout=5.0)
        ui.close()
        server.stop()


@pytest.fixture(scope="module")
def studio(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, StudioUI]]:
    manager = SessionManager(
        Store(tmp_path_factory.mktemp("sessions")), recording=False, rollout=toy_rollout()
    )
    with serve(manager) as served:
        yield served
    manager.close()


VISER_DRAG_WARNING = "Unable to preventDefault inside passive event listener invocation."
"""What viser 1.1.1's web client logs on a pointer drag of a scene node (its listener, not the studio's)."""


def console_errors(log: Any) -> list[str]:
    """The page's console errors but viser's own drag warning."""
    return [e for e in log.console_errors if e != VISER_DRAG_WARNING]


def hand_at_rest(session: Session, timeout: float = 60.0) -> np.ndarray:
    """The hand once it has not moved by 0.5 mm for 0.5 s (the live worker has let the arm settle)."""
    deadline, still_since = time.monotonic() + timeout, time.monotonic()
    last = np.asarray(session.recording_state()["hand"])
    while time.monotonic() - still_since < 0.5:
        assert time.monotonic() < deadline, "the hand did not come to rest"
        time.sleep(0.05)
        hand = np.asarray(session.recording_state()["hand"])
        if np.linalg.norm(hand - last) > 5e-4:
            last, still_since = hand, time.monotonic()
    return last


def open_studio(page: Page, address: str, ui: StudioUI, width: int = 1280) -> tuple[Session, Any, ClientView]:
    """Landing page -> Start -> the studio; the session, the browser's viser client and its view."""
    page.goto(address + "/")
    page.get_by_role("link", name="Start").click()
    page.wait_for_url(f"{address}/viser/s/*/", timeout=120_000)
    page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=60_000)
    session = ui.manager.get(urlsplit(page.url).path.rstrip("/").split("/")[-1])
    deadline = time.monotonic() + 60.0
    while not ui.views(session.id) and time.monotonic() < deadline:
        page.wait_for_timeout(100)
    view = ui.views(session.id)[0]
    client = view.client
    while client.camera.image_width != width and time.monotonic() < deadline:
        page.wait_for_timeout(100)
    return session, client, view


def in_view(client: Any, points: np.ndarray, canvas: dict[str, float]) -> bool:
    """Whether every point projects inside the canvas with the browser's camera."""
    try:
        uv = np.array([screen_point(client.camera, p, canvas) for p in points])
    except ValueError:  # behind the camera
        return False
    inside_x = (uv[:, 0] >= canvas["x"]) & (uv[:, 0] <= canvas["x"] + canvas["width"])
    inside_y = (uv[:, 1] >= canvas["y"]) & (uv[:, 1] <= canvas["y"] + canvas["height"])
    return bool(np.all(inside_x & inside_y))


def test_after_load_the_arm_and_every_object_lie_inside_the_view(
    chromium: Browser, studio: tuple[str, StudioUI]
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        session, client, view = open_studio(page, address, ui)
        canvas = page.locator("canvas").first.bounding_box()
        assert canvas is not None
        points = view.framed_points()
        assert len(points) > 8 * len(session.scene)  # the robot's bodies and each object's corners
        deadline = time.monotonic() + 30.0
        while not in_view(client, points, canvas) and time.monotonic() < deadline:
            page.wait_for_timeout(100)  # the camera the server set, as the browser reports it back
        assert in_view(client, points, canvas)
        assert client.camera.position[2] > load_robot(session.robot).table_height  # above the table
        for name in ("Top", "Side", "Front", "Reset"):
            page.get_by_role("button", name=name, exact=True).click()
            deadline = time.monotonic() + 30.0
            wanted = np.asarray(VIEWS[name], float) * [1, 1 if session.arm == "right" else -1, 1]
            while time.monotonic() < deadline:
                direction = client.camera.position - client.camera.look_at
                if np.dot(direction, wanted) / np.linalg.norm(direction) / np.linalg.norm(wanted) > 0.99:
                    break
                page.wait_for_timeout(100)
            assert in_view(client, points, canvas), name
    assert console_errors(log) == [] and log.page_errors == []


def test_dragging_the_hand_onto_the_box_with_the_mouse_records_a_demonstration_that_reaches_it(
    chromium: Browser, studio: tuple[str, StudioUI], tmp_path: Path
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        started = time.perf_counter()
        session, client, view = open_studio(page, address, ui)
        interactive = time.perf_counter() - started
        canvas = page.locator("canvas").first.bounding_box()
        assert canvas is not None
        hand = np.asarray(session.recording_state()["hand"])
        box = session.scene["box"]
        drop = box.position + [0.0, 0.0, box.half_size[2] + DROP_HEIGHT]  # where the task counts as reached
        t0 = time.perf_counter()
        mouse_drag(
            page, screen_point(client.camera, hand, canvas), screen_point(client.camera, drop, canvas), 30
        )
        deadline = time.monotonic() + 60.0
        while not session.demonstrations and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        assert len(session.demonstrations) == 1, "the drag recorded no demonstration"
        rest = hand_at_rest(session)
        ball = np.asarray(view.teaching.handle.position)
        note = view.panels.note.content
        # The hand ended where the handle was dropped, or the ball is back on the hand and the page says why.
        assert np.linalg.norm(rest - drop) < 0.01 or ("short of where you pulled it" in note), (rest, drop)
        np.testing.assert_allclose(ball, rest, atol=2e-3)  # the ball never leaves the hand
        page.get_by_text("✔ reached the box").first.wait_for(state="visible", timeout=60_000)  # the verdict
        page.screenshot(path=str(tmp_path / "studio.png"))
        print(
            f"\nStart click to interactive studio: {interactive:.2f} s;"
            f" drag {time.perf_counter() - t0:.2f} s;"
            f" hand {100 * np.linalg.norm(rest - drop):.1f} cm from the drop point"
        )
    demo = session.demonstrations[0]
    assert demo.meta["source"] == "kinesthetic" and demo.t.size > 20
    assert get_task("box").success(demo.hand_path, session.scene, False)  # what the session got reaches it
    assert (tmp_path / "studio.png").stat().st_size > 10_000
    assert log.external_requests() == []
    assert console_errors(log) == [] and log.page_errors == []
    assert any(url.startswith(address.replace("http", "ws") + "/viser/s/") for url in log.requests)


def test_after_a_practice_only_the_configured_number_of_trials_is_drawn(
    chromium: Browser, studio: tuple[str, StudioUI]
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        session, client, view = open_studio(page, address, ui)
        session.auto_demonstrate(2, seed=2)
        session.train(components=2)
        job = session.start_relearning(method="taguchi", budget=200, seed=0, stop_on_success=False)
        deadline = time.monotonic() + 300.0
        while session.job(job["id"])["status"] == "running" and time.monotonic() < deadline:
            page.wait_for_timeout(200)
        trials = len(session.job(job["id"])["trials"])
        assert trials > TRIALS_DRAWN
        deadline = time.monotonic() + 30.0
        while len(view.trial_lines) != TRIALS_DRAWN and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        assert len(view.trial_lines) == TRIALS_DRAWN  # of the trials run, the best and the latest
        page.get_by_role("tab", name="Practise").click(timeout=120_000, no_wait_after=True)
        page.get_by_text("Reward per trial", exact=False).first.wait_for(state="visible")
    assert console_errors(log) == [] and log.page_errors == []


def test_a_reload_returns_to_the_same_session_and_watch_is_read_only(
    chromium: Browser, studio: tuple[str, StudioUI]
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        page.goto(address + "/viser/")
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=120_000)
        first = page.url
        page.reload()
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=120_000)
        assert page.url == first
        session_id = urlsplit(first).path.rstrip("/").split("/")[-1]
        assert page.get_by_text(f"Session {session_id}").count() >= 1
        page.goto(f"{address}/viser/?session={session_id}&watch=1")
        page.get_by_text("Watching a session, read-only").wait_for(state="visible", timeout=120_000)
        key = ui.manager.watch_key(session_id)
        assert urlsplit(page.url).path == f"/viser/w/{key}/" and session_id not in page.url
        assert page.get_by_text("Record", exact=True).count() == 0
        assert page.get_by_text("Drop a panel here").count() == 0  # no empty tab row on the watch page
        assert page.get_by_text(session_id).count() == 0  # the id, which commands the session, stays hidden
        assert page.request.get(f"{address}/viser/w/{'0' * 24}/").status == 404
    assert log.external_requests() == []
    assert console_errors(log) == [] and log.page_errors == []


def test_after_a_robot_change_the_arm_and_every_object_lie_inside_the_view(
    chromium: Browser, studio: tuple[str, StudioUI]
) -> None:
    address, ui = studio
    with open_page(chromium) as (page, log):
        session, client, view = open_studio(page, address, ui)
        table = load_robot(session.robot).table_height
        far = {"name": "obstacle", "kind": "obstacle", "position": [0.44, 0.3, table + 0.05],
               "size": [0.05, 0.05, 0.1]}  # fmt: skip
        session.set_scene([*(o.to_dict() for o in session.scene), far])  # the learner's, at the far corner
        canvas = page.locator("canvas").first.bounding_box()
        assert canvas is not None
        client.camera.look_at = client.camera.look_at + np.array([0.0, 0.0, 1.0])  # the learner looked away
        deadline = time.monotonic() + 30.0
        while in_view(client, view.framed_points(), canvas) and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        assert not in_view(client, view.framed_points(), canvas)
        page.get_by_text("Robot and task", exact=True).click()
        page.get_by_role("combobox", name="Robot", exact=True).click()
        page.get_by_role("option", name="Robota II", exact=True).click()
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            views = ui.views(session.id)  # empty for a moment while the view is rebuilt
            if session.robot == "robota2" and views and views[0] is not view:
                break
            page.wait_for_timeout(100)
        assert session.robot == "robota2"
        view = ui.views(session.id)[0]  # rebuilt for the new robot
        new_table = load_robot(session.robot).table_height
        assert abs(new_table - table) > 0.005  # another robot, another table
        points = view.framed_points()
        obstacle = session.scene["obstacle"]  # the learner's, re-placed on the new table
        assert obstacle.position[2] - obstacle.half_size[2] == pytest.approx(new_table, abs=1e-6)
        assert len(points) > 8 * len(session.scene)  # the new robot's bodies and each object's corners
        deadline = time.monotonic() + 30.0
        while not in_view(client, points, canvas) and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        assert in_view(client, points, canvas), (client.camera.position, client.camera.look_at)
        assert client.camera.position[2] > new_table  # above the new robot's table
    assert console_errors(log) == [] and log.page_errors == []
