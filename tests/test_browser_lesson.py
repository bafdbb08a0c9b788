"""The guided lesson in headless Chromium, step by step, with a screenshot of each (the README shows them).

Run with ``RBD_SCREENSHOTS=docs/screenshots`` to write the pictures there; otherwise they go to a temporary
folder. The session uses the real reproduction and relearning (studio.arm.rollout), as ``studio serve`` does.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest
from browser import launch, open_page
from test_browser_studio import console_errors, open_studio, serve

from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.store.folder import Store
from studio.tasks.box import default_scene
from studio.ui.studio import StudioUI

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

WIDTH, HEIGHT = 1100, 700
"""Viewport of the screenshots [px] (small pictures, the panel still readable)."""


@pytest.fixture(scope="module")
def chromium() -> Iterator[Browser]:
    with launch() as browser:
        yield browser


@pytest.fixture(scope="module")
def studio(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, StudioUI]]:
    manager = SessionManager(Store(tmp_path_factory.mktemp("sessions")), recording=False)
    with serve(manager) as served:
        yield served
    manager.close()


def press(page: Page, role: str, name: str) -> None:
    """Click a button or a tab by its name (a dispatched click: a busy software-rendered page can take
    longer than Playwright's pointer checks allow)."""
    locator = page.get_by_role(role, name=name).first  # type: ignore[arg-type]
    locator.wait_for(state="attached", timeout=120_000)
    if role == "tab":  # a tab opens on the pointer's press, not on a click event
        locator.click(timeout=120_000, no_wait_after=True)
    else:
        locator.dispatch_event("click", timeout=120_000)


def try_it(page: Page, session: Session, number: int) -> None:
    """Press Try it until the session has its ``number``-th reproduction (a press a busy page dropped is
    pressed again), then wait for the status that says so."""
    for _ in range(3):
        press(page, "button", "Try it")
        deadline = time.monotonic() + 60.0
        while len(session.reproductions) < number and time.monotonic() < deadline:
            page.wait_for_timeout(200)
        if len(session.reproductions) >= number:
            break
    else:
        status = page.locator("body").inner_text()[:400].replace("\n", " | ")
        raise AssertionError(f"Try {number}: none of 3 presses made a reproduction; the page says: {status}")
    # A dropped press pressed again may have been taken after all: the status then counts past ``number``.
    later = "|".join(str(n) for n in range(number, number + 5))
    page.get_by_text(re.compile(rf"Try ({later}):")).first.wait_for(state="visible", timeout=120_000)


def small_png(path: Path) -> None:
    """Rewrite the screenshot ``path`` with a 256-colour palette (a third of the size, for the README)."""
    from PIL import Image

    with Image.open(path) as image:
        image.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def wait_until(page: Page, condition, timeout: float = 120.0) -> None:  # noqa: ANN001
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        page.wait_for_timeout(100)


def test_the_lesson_step_by_step(chromium: Browser, studio: tuple[str, StudioUI], tmp_path: Path) -> None:
    address, ui = studio
    folder = Path(os.environ.get("RBD_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    with open_page(chromium, WIDTH, HEIGHT) as (page, log):
        session, client, view = open_studio(page, address, ui, width=WIDTH)

        page.add_style_tag(content=".mantine-Notifications-root { display: none; }")  # headless: no GPU note

        def shot(name: str) -> None:
            page.mouse.move(5, HEIGHT - 5)  # no tooltip in the picture
            page.wait_for_timeout(3000)  # the last poses and overlays drawn, the first view faded in (busy)
            page.screenshot(path=str(folder / f"{name}.png"), timeout=120_000)  # busy: slow to render
            small_png(folder / f"{name}.png")

        shot("0-start")
        press(page, "button", "Show me (auto-demonstrate)")  # 1. teach the box task
        wait_until(page, lambda: len(session.demonstrations) == 4)
        page.get_by_text("Show me added 4 demonstrations").wait_for(state="visible", timeout=60_000)
        press(page, "tab", "Learn")
        press(page, "button", "Teach")
        page.get_by_text("What it learned:").wait_for(state="visible", timeout=120_000)
        shot("1-teach")
        try_it(page, session, 1)  # 2. try it, then move the box
        box = session.scene["box"]
        session.set_scene([{**box.to_dict(), "position": (box.position + [0.02, 0.03, 0.0]).tolist()}])
        view.actions.reproduce()
        page.get_by_text("Try 2:").first.wait_for(state="visible", timeout=120_000)
        shot("2-move-the-box")
        with_obstacle = default_scene(session.robot, session.arm)  # 3. the obstacle in the way
        session.set_scene([o.to_dict() for o in with_obstacle])
        try_it(page, session, 3)
        shot("3-obstacle")
        press(page, "tab", "Practise")  # 4. let it practise
        view.controls["budget"].value = 60  # what typing 60 does
        press(page, "button", "Let it practise")
        page.get_by_text("Practice done").first.wait_for(state="visible", timeout=180_000)
        job = session.list_jobs()[-1]
        assert job["success"], {k: v for k, v in job.items() if k != "trials"}
        press(page, "tab", "Learn")  # Try it again: the practised motion plays, and the page says so
        try_it(page, session, 4)
        assert session.reproductions[-1]["played"] == f"practised: taguchi, job {job['id']}"
        assert session.reproductions[-1]["success"]
        page.get_by_text(f"(Taguchi, job {job['id']})").first.wait_for(state="visible", timeout=60_000)
        shot("4-practise")
        press(page, "tab", "Practise")
        view.controls["budget"].value = 15
        press(page, "button", "Compare methods")  # 5. compare the methods
        page.get_by_text("Compared the practice methods").first.wait_for(state="visible", timeout=300_000)
        shot("5-compare")
    for name in ("0-start", "1-teach", "2-move-the-box", "3-obstacle", "4-practise", "5-compare"):
        assert 10_000 < (folder / f"{name}.png").stat().st_size < 250_000
    assert len(session.list_jobs()) == 4
    assert console_errors(log) == [] and log.page_errors == []
