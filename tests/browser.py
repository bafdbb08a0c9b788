"""A real headless Chromium for end-to-end tests, driven by the PyPI ``playwright`` package.

The browser is the system's (Debian ``chromium-headless-shell`` or ``chromium``), never one downloaded by
``playwright install``. :func:`chromium_executable` finds it, :func:`launch` starts it, :func:`open_page`
opens a page and records every request URL and every console error or uncaught page error, so a test can
assert that the studio works offline and cleanly; :func:`screen_point` and :func:`mouse_drag` let a test
use the mouse on 3-D nodes. Tests that use it are skipped, with the reason, when no browser is found.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import urlsplit

import numpy as np
import numpy.typing as npt
import pytest
import viser
import viser.transforms as vtf

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

CANDIDATES = (
    "/usr/bin/chromium-headless-shell",
    "/usr/lib/chromium/chromium-headless-shell",
    "/usr/lib/chromium/headless_shell",
    "/usr/bin/chromium",
)
"""Where Debian's packages put the browser (headless shell first: smaller and faster to start)."""

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
)
"""Launch flags: no sandbox (containers), software rendering, nothing fetched in the background."""

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")


def chromium_executable() -> str | None:
    """The browser to use: ``$PLAYWRIGHT_CHROMIUM_EXECUTABLE``, else the first of :data:`CANDIDATES`
    (or ``chromium`` on the PATH) that exists; None when there is none."""
    override = os.environ.get("PLAYWRIGHT_CHROMIUM_EXECUTABLE")
    if override:
        return override if Path(override).exists() else None
    for candidate in CANDIDATES:
        if Path(candidate).exists():
            return candidate
    return shutil.which("chromium") or shutil.which("chromium-headless-shell")


@dataclass
class BrowserLog:
    """What the page did: every request URL, console errors and uncaught page errors."""

    requests: list[str] = field(default_factory=list)
    console_errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)

    def external_requests(self) -> list[str]:
        """Requests to anything but this machine (data: and blob: URLs are local)."""
        return [
            url
            for url in self.requests
            if urlsplit(url).scheme not in ("data", "blob", "about")
            and urlsplit(url).hostname not in LOCAL_HOSTS
        ]


def skip_reason() -> str | None:
    """Why browser tests cannot run here, or None when they can."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed (pip install playwright; never `playwright install`)"
    if chromium_executable() is None:
        return (
            "no Chromium found (apt-get install chromium-headless-shell, or set "
            f"PLAYWRIGHT_CHROMIUM_EXECUTABLE); looked in {', '.join(CANDIDATES)}"
        )
    return None


@contextmanager
def launch() -> Iterator[Browser]:
    """Headless Chromium with :data:`FLAGS`; skips the calling test (with :func:`skip_reason`) when no
    browser can run. One launch costs about a second: share it between the tests of a module."""
    reason = skip_reason()
    if reason is not None:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_executable(), args=list(FLAGS))
        try:
            yield browser
        finally:
            browser.close()


PAGE_TIMEOUT_MS = 120_000
"""Playwright's waits for an action or a navigation (its default, 30 s, failed clicks at load 12-14)."""


@contextmanager
def open_page(browser: Browser, width: int = 1280, height: int = 800) -> Iterator[tuple[Page, BrowserLog]]:
    """A page in a fresh context (no cookies or storage shared with other pages) and the log of what it
    requested (pages and websockets) and reported."""
    log = BrowserLog()
    context = browser.new_context(viewport={"width": width, "height": height})
    try:
        page = context.new_page()
        page.set_default_timeout(PAGE_TIMEOUT_MS)  # clicks and waits on a shared, busy machine (load 10+)
        page.set_default_navigation_timeout(PAGE_TIMEOUT_MS)
        page.on("request", lambda request: log.requests.append(request.url))
        page.on("websocket", lambda socket: log.requests.append(socket.url))
        page.on("console", lambda msg: log.console_errors.append(msg.text) if msg.type == "error" else None)
        page.on("pageerror", lambda error: log.page_errors.append(str(error)))
        yield page, log
    finally:
        context.close()


def screen_point(
    camera: viser.CameraHandle, point: npt.ArrayLike, canvas: dict[str, float]
) -> tuple[float, float]:
    """Page coordinates [px] of the world ``point`` (3,) seen by a browser's ``camera`` (``client.camera``:
    pose T_world_camera in the OpenCV convention, +z forward, +y down; vertical ``fov``), on the ``canvas``
    bounding box (``page.locator("canvas").first.bounding_box()``). Lets a test click a node or grab a
    gizmo's arrow with the mouse."""
    rotation = vtf.SO3(np.asarray(camera.wxyz)).as_matrix()
    x, y, z = rotation.T @ (np.asarray(point, dtype=float) - np.asarray(camera.position))
    if z <= 0:
        raise ValueError(f"point: {np.asarray(point).tolist()} is behind the camera")
    width, height = camera.image_width, camera.image_height
    focal = 0.5 * height / np.tan(0.5 * camera.fov)
    u, v = 0.5 * width + focal * x / z, 0.5 * height + focal * y / z
    return canvas["x"] + u * canvas["width"] / width, canvas["y"] + v * canvas["height"] / height


def mouse_drag(page: Page, start: tuple[float, float], end: tuple[float, float], steps: int = 10) -> None:
    """Press the left button at ``start``, move to ``end`` in ``steps`` moves about 50 ms apart (the rate
    of a hand), release."""
    page.mouse.move(*start)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(
            start[0] + (end[0] - start[0]) * k / steps, start[1] + (end[1] - start[1]) * k / steps
        )
        page.wait_for_timeout(50)
    page.mouse.up()
