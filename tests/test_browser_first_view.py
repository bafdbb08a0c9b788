"""The first view of every robot in headless Chromium: a new session's teaching hand (and its handle) is
above the table top and inside the view, the arm and every object too, and so after a robot change from
the panel (Robota II's ``home`` keyframe hangs its hands under the table; the session shows the default
start instead)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest
from browser import open_page
from test_browser_studio import chromium, console_errors, in_view, studio  # noqa: F401

from studio.session.session import Session
from studio.sim.robot import load_robot
from studio.ui.panels import ROBOT_LABELS
from studio.ui.studio import StudioUI
from studio.ui.teach import HANDLE_RADIUS

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

NEXT = {"hoap3": "robota2", "robota2": "hoap2", "hoap2": "robota2"}
"""The robot each test changes to from the panel (Robota II, whose hands hang, at least once)."""


def open_session(page: Page, address: str, ui: StudioUI, session: Session, old: Any = None) -> Any:
    """The studio page of ``session`` and this browser's view (not ``old``, the view before a rebuild),
    once the browser reports its camera."""
    if old is None:
        page.goto(f"{address}/viser/s/{session.id}/")
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=60_000)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        views = ui.views(session.id)  # empty for a moment while the view is rebuilt
        if views and views[0] is not old and views[0].client.camera.image_width == 1280:
            return views[0]
        page.wait_for_timeout(100)
    raise AssertionError("no view of the session")


def assert_hand_shown(page: Page, session: Session, view: Any) -> None:
    """The hand above the table top, its handle on it, and the hand, the arm and every object in view."""
    table = load_robot(session.robot).table_height
    with session.lock:
        hand = session.world().hand_position()
    assert hand[2] > table + 0.05, (session.robot, hand)  # above the table top, where it can be grabbed
    np.testing.assert_allclose(view.teaching.handle.position, hand, atol=1e-6)
    canvas = page.locator("canvas").first.bounding_box()
    assert canvas is not None
    handle = hand + HANDLE_RADIUS * np.array([[0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0]])
    client = view.client
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        points = np.vstack([view.framed_points(), handle])
        if in_view(client, points, canvas):
            break
        page.wait_for_timeout(100)  # the camera the server set, as the browser reports it back
    assert in_view(client, points, canvas), (session.robot, client.camera.position, client.camera.look_at)
    assert client.camera.position[2] > table  # above the table


@pytest.mark.parametrize("robot", ["hoap3", "hoap2", "robota2"])
def test_a_new_session_and_a_robot_change_show_the_hand_above_the_table_and_in_view(
    chromium: Browser,  # noqa: F811
    studio: tuple[str, StudioUI],  # noqa: F811
    robot: str,
) -> None:
    address, ui = studio
    session = ui.manager.create(robot=robot, task="box")
    with open_page(chromium) as (page, log):
        view = open_session(page, address, ui, session)
        assert_hand_shown(page, session, view)
        then = NEXT[robot]
        page.get_by_text("Robot and task", exact=True).click(timeout=90_000)  # a busy machine
        page.get_by_role("combobox", name="Robot", exact=True).click()
        label = next(k for k, v in ROBOT_LABELS.items() if v == then)
        page.get_by_role("option", name=label, exact=True).click()
        deadline = time.monotonic() + 60.0
        while session.robot != then and time.monotonic() < deadline:
            page.wait_for_timeout(100)
        assert session.robot == then
        assert_hand_shown(page, session, open_session(page, address, ui, session, old=view))
    assert console_errors(log) == [] and log.page_errors == []
