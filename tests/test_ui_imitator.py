"""The imitator robot's body in the studio (studio/ui/imitator_body.py), driven by a fake browser: after an
imitator's Try it its body is drawn in place of the demonstrator, posed by its reproduction's joint angles."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import viser.transforms as vtf
from test_imitator import teach_robota_and_try_it_on_hoap3
from test_ui_studio import manager, open_browser, session_of, studio, wait_for  # noqa: F401
from ui_client import FakeBrowser

from studio import ui as studio_ui
from studio.sim.robot import load_robot
from studio.ui import render
from studio.ui.imitator_body import OBJECTS, ROOT, ImitatorBody, imitator_objects, imitator_poses
from studio.ui.studio import StudioUI
from studio.ui.teach import HANDLE
from studio.ui.view_protocol import StudioView


def _last(browser: FakeBrowser, kind: str, name: str) -> dict | None:
    """The last ``kind`` message the browser received for the scene node ``name``."""
    with browser._lock:
        found = [m for m in browser.messages if m["type"] == kind and m.get("name") == name]
    return found[-1] if found else None


def _visible(browser: FakeBrowser, name: str) -> bool | None:
    """The visibility the browser was last told for the scene node ``name`` (None: never told)."""
    return (_last(browser, "SetSceneNodeVisibilityMessage", name) or {}).get("visible")


def _drawn_hand(browser: FakeBrowser, body: int, site_pos: np.ndarray) -> np.ndarray | None:
    """Where the browser draws the point ``site_pos`` of the imitator's body ``body`` [m]."""
    name = f"{ROOT}/body{body}"
    position, orientation = name in browser.positions, _last(browser, "SetOrientationMessage", name)
    if not position or orientation is None:
        return None
    pose = vtf.SE3.from_rotation_and_translation(
        vtf.SO3(np.asarray(orientation["wxyz"])), np.asarray(browser.positions[name])
    )
    return pose @ site_pos


def test_an_imitators_try_it_draws_its_body_where_its_joint_angles_put_it(studio: StudioUI) -> None:  # noqa: F811
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        teach_robota_and_try_it_on_hoap3(browser, session)
        reproduction = session.reproduction(session.reproductions[0]["id"])
        assert reproduction["imitator"] == "hoap3"

        hoap3 = load_robot("hoap3")
        model = hoap3.mj_model
        shells = {f"{ROOT}/body{model.geom_bodyid[g]}/geom{g}" for g in render.visual_geoms(model)}
        browser.wait_until(lambda: shells <= set(browser.nodes), timeout=20.0)  # every shell drawn
        demonstrator = load_robot("robota2").mj_model
        for b in range(demonstrator.nbody):  # the demonstrator is hidden in its place
            browser.wait_until(
                lambda b=b: (
                    (_last(browser, "SetSceneNodeVisibilityMessage", f"/robot/body{b}") or {}).get("visible")
                    is False
                ),
                timeout=10.0,
            )

        seen = imitator_objects(session.scene, "robota2", "hoap3", reproduction["arm"])  # where it reproduced
        box = f"{OBJECTS}/box"
        browser.wait_until(lambda: box in browser.positions, timeout=10.0)
        np.testing.assert_allclose(browser.positions[box], seen["box"].position, atol=1e-9)
        assert np.linalg.norm(seen["box"].position - session.scene["box"].position) > 0.01  # rescaled (3.4.3)
        browser.wait_until(
            lambda: (
                (_last(browser, "SetSceneNodeVisibilityMessage", "/objects/box") or {}).get("visible")
                is False
            )
        )  # the demonstrator's box is hidden with it
        browser.wait_until(lambda: _visible(browser, HANDLE) is False, timeout=10.0)  # no handle in mid-air

        arm = hoap3.arm(reproduction["arm"])
        q = np.asarray(reproduction["joint_angles"])
        site = model.site(arm.hand_site)
        body, site_pos = int(site.bodyid[0]), np.asarray(site.pos)
        final = arm.hand_position(q[-1])  # Pinocchio, independent of the drawing
        start = arm.hand_position(q[0])
        assert np.linalg.norm(final - start) > 0.02  # the reproduction moves the hand: the pose is telling

        def at_final(browser: FakeBrowser = browser) -> bool:
            drawn = _drawn_hand(browser, body, site_pos)
            return drawn is not None and bool(np.linalg.norm(drawn - final) < 1e-5)

        browser.wait_until(at_final, timeout=30.0)  # the playback ends at the final posture
        xpos, _ = imitator_poses("hoap3", reproduction["joint_names"], q[-1:])
        for link in arm.link_names:  # every moving link where forward kinematics puts it
            b = model.body(link).id
            np.testing.assert_allclose(browser.positions[f"{ROOT}/body{b}"], xpos[0, b], atol=1e-6)

        with open_browser(studio, f"/{studio.secret}/s/{session.id}") as reloaded:  # a reload: final posture
            reloaded.wait_until(lambda: shells <= set(reloaded.nodes), timeout=20.0)
            reloaded.wait_until(lambda: at_final(reloaded), timeout=20.0)
            reloaded.wait_until(lambda: _visible(reloaded, HANDLE) is False, timeout=10.0)

        browser.click_button("New start")  # the demonstrator's hand moves: it comes back, the imitator goes
        browser.wait_until(
            lambda: not any(n.startswith((ROOT + "/", OBJECTS)) for n in browser.nodes), timeout=20.0
        )
        browser.wait_until(
            lambda: (
                (_last(browser, "SetSceneNodeVisibilityMessage", "/objects/box") or {}).get("visible") is True
            )
        )
        browser.wait_until(
            lambda: (
                (_last(browser, "SetSceneNodeVisibilityMessage", "/robot/body1") or {}).get("visible") is True
            ),
            timeout=10.0,
        )
        browser.wait_until(lambda: _visible(browser, HANDLE) is True, timeout=10.0)  # back on the hand


def test_the_imitator_body_is_typed_with_the_view_protocol() -> None:
    """Nothing in studio/ui takes its view as ``Any``; what the body uses of it is in ``StudioView``."""
    annotation = inspect.signature(ImitatorBody.__init__).parameters["view"].annotation
    assert annotation in (StudioView, "StudioView")
    assert {"object_nodes", "robot_view", "session", "client"} <= set(StudioView.__annotations__)
    assert "show_handle" in vars(StudioView)
    sources = {p.name: p.read_text() for p in Path(studio_ui.__file__).parent.glob("*.py")}
    assert [name for name, text in sources.items() if "view: Any" in text] == []
