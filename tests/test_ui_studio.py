"""The browser studio driven by fake browsers (tests/ui_client.py); the assertions are on the sessions."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from pathlib import Path

import msgspec
import numpy as np
import pytest
import ui_client
import viser
import websockets.sync.client
from fastapi import FastAPI, WebSocketDisconnect
from fastapi.testclient import TestClient
from test_session import toy_rollout
from ui_client import FakeBrowser

from studio.api.security import SecurityMiddleware, Settings
from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.sim.robot import load_robot
from studio.store.folder import Store
from studio.ui import app_shell, gate, overlays
from studio.ui.camera import ABOVE_TABLE
from studio.ui.panels import PRACTICE_BUDGET, joint_label, normalised, plural, relative_weights
from studio.ui.pointer import ray_on_table
from studio.ui.studio import StudioUI
from studio.ui.teach import HANDLE
from studio.ui.view_protocol import StudioView, TryIt
from studio.ui.wording import OUT_OF_REACH, curve_data, plain_error, practice_words

OWN_PAGE = {"host": "127.0.0.1:8000", "cookie": "studio_token=secret-token"}
"""What the browser sends with the page's websocket once ``/viser/?token=...`` has set the cookie."""


def wait_for(condition, timeout: float = 20.0) -> None:  # noqa: ANN001
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.02)


def wait_still(session: Session, timeout: float = 30.0) -> np.ndarray:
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


@pytest.fixture
def manager(tmp_path: Path) -> Iterator[SessionManager]:
    m = SessionManager(Store(tmp_path), recording=False, rollout=toy_rollout(delay=0.05))
    yield m
    m.close()


@pytest.fixture
def studio(manager: SessionManager) -> Iterator[StudioUI]:
    server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, server)
    ui.start()
    yield ui
    ui.close()
    server.stop()


def close_code(server: viser.ViserServer, origin: str | None) -> int | None:
    """The close code viser's own port answers a websocket from ``origin`` with before any message."""
    url = f"ws://127.0.0.1:{server.get_port()}/"
    with websockets.sync.client.connect(url, subprotocols=[gate.SUBPROTOCOL], origin=origin) as connection:
        try:
            connection.recv(timeout=5.0)
        except websockets.exceptions.ConnectionClosed as closed:
            return None if closed.rcvd is None else closed.rcvd.code
    return None


def open_browser(ui: StudioUI, path: str = "") -> FakeBrowser:
    browser = FakeBrowser.connect(f"ws://127.0.0.1:{ui.server.get_port()}{path}")
    browser.wait_for_gui("Expert" if "watch" in path else "Record", timeout=20.0)
    return browser


def session_of(ui: StudioUI, browser: FakeBrowser) -> Session:
    browser.wait_until(lambda: any("Session `" in str(e.get("_markdown")) for e in browser.gui.values()))
    info = next(e["_markdown"] for e in browser.gui.values() if "Session `" in str(e.get("_markdown")))
    session_id = info.split("`")[1]
    wait_for(lambda: session_id in ui.lives and ui.lives[session_id].views)
    return ui.manager.get(session_id)


def test_dragging_the_hand_records_the_dragged_path(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        browser.wait_until(lambda: HANDLE in browser.owners)
        with session.lock:
            hand = session.world().hand_position()
        path = np.linspace(hand, hand + [0.0, -0.04, -0.05], 24)  # outwards and down: reachable
        browser.drag_node(HANDLE, path, rate_hz=20.0)
        wait_for(lambda: len(session.demonstrations) == 1)
        demo = session.demonstrations[0]
        assert demo.meta["source"] == "kinesthetic" and demo.t.size > 50  # 100 Hz for over a second
        assert np.linalg.norm(demo.hand_path[0] - hand) < 0.01
        # The hand followed the drag: it moved towards the last target by most of the way.
        travelled = np.dot(demo.hand_path[-1] - hand, path[-1] - hand) / np.sum((path[-1] - hand) ** 2)
        assert travelled > 0.5
        assert studio.lives[session.id].frames_sent > 10  # the arm was redrawn while it moved


def test_record_stop_slider_dropdown_and_relearn(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        browser.click_button("Record")
        wait_for(lambda: session.recording_state()["recording"])
        browser.set_gui_value("elbow [deg]", -30.0)  # a joint slider moves the hand (it starts at -60)
        time.sleep(0.6)
        browser.click_button("Stop")
        wait_for(lambda: len(session.demonstrations) == 1)
        assert not session.recording_state()["recording"]
        assert np.ptp(session.demonstrations[0].joint_angles[:, 3]) > 0.1  # the elbow moved
        browser.wait_for_gui("Delete #0")  # the list of demonstrations, one Delete button each
        browser.click_button("Delete #0")
        wait_for(lambda: len(session.demonstrations) == 0)

        browser.click_button("Show me (auto-demonstrate)")
        wait_for(lambda: len(session.demonstrations) == 4, timeout=60.0)
        browser.set_gui_value("Weight: hand path", 0.6)  # the other two rescale to sum 1
        uuids = [browser.gui_uuid(label) for label in ("Weight: posture", "Weight: hand to objects")]
        browser.wait_until(
            lambda: all(browser.gui[u]["value"] == pytest.approx(0.2, abs=0.01) for u in uuids)
        )
        browser.set_gui_value("Model detail", "3")
        browser.click_button("Teach")
        wait_for(lambda: session.model is not None, timeout=60.0)
        assert set(session.model_info["components"].values()) == {3}
        assert session.model_info["alphas"]["hand"] == pytest.approx(0.6, abs=0.02)

        box = session.scene["box"].position.copy()
        start = len(browser.messages)
        grabbed = box + [0.0, 0.0, 0.5 * session.scene["box"].size[2]]  # the box itself: no gizmo
        browser.drag_node("/objects/box/wall_nx", np.linspace(grabbed, grabbed + [0.03, -0.03, 0.0], 6))
        browser.wait_for(lambda m: m.get("name") == "/plan/live", start=start)  # the plan followed the box
        wait_for(lambda: len(session.reproductions) == 1)  # on release: stored and reproduced
        assert session.scene["box"].position[:2] == pytest.approx(box[:2] + [0.03, -0.03], abs=1e-6)
        assert session.reproductions[0]["method"] == "gamma-ik"  # the default weighs the views (3.29)

        browser.set_gui_value("Trials", 40)
        browser.click_button("Let it practise")
        wait_for(lambda: session.list_jobs())
        job = session.list_jobs()[-1]
        assert job["status"] == "running" and job["budget"] == 40
        assert job["options"]["stop_on_success"] is False  # the whole budget: the curve shows the rise
        wait_for(lambda: browser.gui[browser.gui_uuid("Cancel")].get("disabled") is False)
        wait_for(lambda: len(session.job(job["id"])["trials"]) >= 2)
        browser.click_button("Cancel")
        wait_for(lambda: session.job(job["id"])["status"] in ("cancelled", "done"))
        trials = len(session.job(job["id"])["trials"])
    with open_browser(studio, f"/{studio.secret}/s/{session.id}") as reloaded:  # a reload: the same session
        assert session_of(studio, reloaded).id == session.id

        def curve_length() -> int | None:
            curves = [e for e in reloaded.gui.values() if str(e.get("title")).startswith("Reward per trial")]
            return len(curves[0]["data"][1]) if curves else None

        reloaded.wait_until(lambda: curve_length() == trials)  # the reward curve is redrawn from the session


def test_two_browsers_get_two_sessions_and_a_watcher_mirrors_its_owner(studio: StudioUI) -> None:
    with open_browser(studio) as first, open_browser(studio) as second:
        one, two = session_of(studio, first), session_of(studio, second)
        assert one.id != two.id
        with open_browser(studio, f"/{studio.secret}/s/{one.id}/watch") as watcher:
            assert not any(e.get("label") == "Record" for e in watcher.gui.values())  # read-only
            assert HANDLE not in watcher.nodes
            start = len(watcher.messages)
            one.auto_demonstrate(2, seed=3)
            watcher.wait_for(lambda m: m.get("name") == "/demonstrations/paths/path1", start=start)
            assert "/demonstrations/paths/path1" not in second.nodes  # the other session saw nothing
            hand = np.asarray(one.recording_state()["hand"])
            first.drag_node(HANDLE, np.linspace(hand, hand + [0.0, 0.03, 0.0], 6), rate_hz=20.0)
            watcher.wait_for(lambda m: m["type"] == "SetPositionMessage" and m["name"].startswith("/robot/"))


def test_compare_runs_the_three_methods_and_export_downloads(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(2, seed=2)
        session.train(components=2)
        browser.set_gui_value("Trials", 4)
        browser.click_button("Compare methods")
        wait_for(
            lambda: (
                len(session.list_jobs()) == 3 and all(j["status"] != "running" for j in session.list_jobs())
            )
        )
        assert [j["method"] for j in session.list_jobs()] == [
            "taguchi",
            "nac",
            "cmaes",
        ]  # one after the other
        assert all(len(j["trials"]) >= 1 for j in session.list_jobs())
        browser.wait_until(  # the curves of the three methods, together
            lambda: any(
                e.get("title") == "Compare methods" and e.get("visible") for e in browser.gui.values()
            )
        )
        start = len(browser.messages)
        browser.click_button("Export session")
        download = browser.wait_for(lambda m: m["type"] == "FileTransferStartDownload", start=start)
        assert download["filename"] == f"rbd-session-{session.id}.zip" and download["size_bytes"] > 1000


def test_clicking_the_table_places_an_obstacle(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        browser.set_gui_value("Place on click", "obstacle")
        browser.click_scene((0.8, -0.1, 0.9), (-0.6, 0.0, -0.8))  # meets the table top at x = 0.36
        wait_for(lambda: "obstacle" in session.scene)
        obstacle = session.scene["obstacle"]
        assert obstacle.kind == "obstacle" and obstacle.position[:2] == pytest.approx(
            [0.3575, -0.1], abs=0.01
        )
        selected = browser.gui_uuid("Object")
        browser.wait_until(lambda: browser.gui[selected]["value"] == "obstacle")  # the new object is selected
        browser.set_gui_value("Size [m]", (0.05, 0.05, 0.1))
        wait_for(lambda: np.allclose(session.scene["obstacle"].size, (0.05, 0.05, 0.1)))
        browser.click_button("Delete object")
        wait_for(lambda: "obstacle" not in session.scene)


def test_the_robot_dropdown_reconfigures_the_session_and_redraws(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        start = len(browser.messages)
        browser.set_gui_value("Robot", "HOAP-2")
        wait_for(lambda: session.robot == "hoap2")
        browser.wait_for(lambda m: m.get("name") == HANDLE and "props" in m, start=start)
        browser.wait_for_gui("Record")
        assert session.arm == "right" and "box" in session.scene  # the box moved where HOAP-2's arm reaches


def test_normalised_weights_and_the_table_ray() -> None:
    assert normalised([1 / 3, 1 / 3, 1 / 3], 0, 0.5) == pytest.approx([0.5, 0.25, 0.25])
    assert normalised([0.5, 0.5, 0.0], 1, 1.0) == pytest.approx([0.0, 1.0, 0.0])
    assert sum(normalised([0.2, 0.3, 0.5], 2, 0.1)) == pytest.approx(1.0)
    point = ray_on_table(np.array([1.0, 0.0, 1.0]), np.array([-0.6, 0.0, -0.8]), 0.2)
    assert point == pytest.approx([0.4, 0.0, 0.2])
    assert ray_on_table(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.2) is None


def test_the_gate_serves_the_studio_behind_the_token_and_origin(manager: SessionManager) -> None:
    server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, server, token="secret-token")
    ui.start()
    app = FastAPI()
    app.include_router(gate.router(lambda: ui))
    settings = Settings(token="secret-token", port=0)
    guarded = SecurityMiddleware(app, settings=settings)
    try:
        client = TestClient(guarded, base_url="http://127.0.0.1:8000")
        assert client.get("/viser/", follow_redirects=False).status_code == 401
        first = client.get("/viser/?token=secret-token", follow_redirects=False)
        assert first.status_code == 303 and first.headers["location"] == "/viser/"  # the token leaves the URL
        start = client.post("/viser/", headers={"origin": "http://127.0.0.1:8000"}, follow_redirects=False)
        assert start.status_code == 303 and start.headers["location"].startswith("/viser/s/")
        session_id = start.headers["location"].split("/")[3]
        page = client.get(start.headers["location"])
        assert page.status_code == 200 and "<html" in page.text[:500].lower()
        owned = {"cookie": f"{OWN_PAGE['cookie']}; studio_owner={client.cookies['studio_owner']}"}
        with client.websocket_connect(
            f"/viser/s/{session_id}",
            subprotocols=[gate.SUBPROTOCOL],
            headers={**OWN_PAGE, **owned, "origin": "http://127.0.0.1:8000"},
        ) as ws:
            ws.send_bytes(msgspec.msgpack.encode(ui_client._CAMERA.as_serializable_dict()))
            assert len(ws.receive_bytes()) > 16  # viser's first batch, relayed
        with pytest.raises(WebSocketDisconnect):  # another site's page
            with client.websocket_connect(
                f"/viser/s/{session_id}",
                subprotocols=[gate.SUBPROTOCOL],
                headers={**OWN_PAGE, **owned, "origin": "http://evil.test"},
            ) as ws:
                ws.receive_bytes()
        # viser's own port refuses a page that did not come through the gate (token set)
        assert close_code(server, origin="http://evil.test") == 1008
        assert close_code(server, origin=None) == 1008  # not through the gate
    finally:
        ui.close()
        server.stop()


def test_a_connection_from_another_site_is_refused_without_token(studio: StudioUI) -> None:
    assert close_code(studio.server, origin="http://evil.test") == 1008
    own = f"http://127.0.0.1:{studio.server.get_port()}"
    with FakeBrowser.connect(f"ws://127.0.0.1:{studio.server.get_port()}/", origin=own) as browser:
        browser.wait_for_gui("Record", timeout=20.0)  # viser's own page is served


def note_text(browser: FakeBrowser) -> str:
    """The note under the status line (why the hand stopped short)."""
    return " ".join(
        str(e.get("_markdown")) for e in browser.gui.values() if "pulled it" in str(e.get("_markdown"))
    )


def status_text(browser: FakeBrowser) -> str:
    texts = [str(e.get("_markdown")) for e in browser.gui.values() if e.get("_markdown")]
    return next((t for t in texts if "Session `" not in t and "Thesis words" not in t), "")


def test_the_arm_stays_where_it_was_let_go_and_new_start_moves_it(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        assert "New start" in status_text(browser)  # the hint says how to vary the starts
        browser.wait_until(lambda: HANDLE in browser.owners)
        with session.lock:
            hand = session.world().hand_position()
        browser.drag_node(HANDLE, np.linspace(hand, hand + [0.0, -0.03, 0.08], 24), rate_hz=20.0)  # up
        wait_for(lambda: len(session.demonstrations) == 1)
        released = wait_still(session)  # the live worker lets the arm settle after the release
        if np.linalg.norm(released - (hand + [0.0, -0.03, 0.08])) > 0.01:  # not where it was let go: why
            browser.wait_until(lambda: "short of where you pulled it" in note_text(browser), timeout=20.0)
        with session.lock:
            session.world().step(2.0)
            held = session.world().hand_position()
        assert np.linalg.norm(held - released) < 0.01  # it did not sink back
        browser.wait_until(lambda: status_text(browser).startswith("1 demonstration."))

        before = session.recording_state()["joint_angles"]
        browser.click_button("New start")
        wait_for(lambda: not np.allclose(session.recording_state()["joint_angles"], before))
        assert len(session.demonstrations) == 1  # nothing recorded
        q = session.recording_state()["joint_angles"]
        shoulder = browser.gui_uuid("shoulder pitch [deg]")  # the sliders show the new posture
        browser.wait_until(lambda: abs(browser.gui[shoulder]["value"] - np.degrees(q[0])) < 0.1)
    with open_browser(studio, f"/{studio.secret}/s/{session.id}") as reloaded:  # the status says so
        session_of(studio, reloaded)
        reloaded.wait_until(lambda: status_text(reloaded).startswith("1 demonstration."))


def test_try_and_practise_start_where_the_learner_put_the_arm_else_where_the_demonstrations_did(
    studio: StudioUI, monkeypatch: pytest.MonkeyPatch
) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        view = studio.lives[session.id].views[0]
        browser.click_button("New start")
        wait_for(lambda: view.actions.start_chosen)
        chosen = view.actions.start()
        np.testing.assert_allclose(chosen["joint_angles"], session.recording_state()["joint_angles"])
        session.auto_demonstrate(1, seed=1)  # the arm now rests where the demonstration ended
        wait_for(lambda: not view.actions.start_chosen)
        assert view.actions.start() is None
        asked: dict = {}
        monkeypatch.setattr(session, "start_relearning", lambda **kwargs: asked.update(kwargs) or {"id": "j"})
        view.practising.relearn("taguchi")  # no Try yet: where the demonstrations started
        assert asked["start"] is None and asked["stop_if_first_succeeds"] and not asked["stop_on_success"]
        view.actions.tried, view.actions.tried_from = True, chosen
        view.practising.relearn("taguchi")  # after a Try: from where it started
        assert asked["start"] == chosen


def test_practice_words_are_plain_and_the_defaults_show_learning(studio: StudioUI) -> None:
    assert plain_error("InvalidInput: goal: out of reach, the closest hand position stays 0.144 m") == (
        OUT_OF_REACH
    )
    assert plural(1, "trial") == "1 trial" and plural(3, "trial") == "3 trials"
    assert sum(
        relative_weights({"joints": 0.19, "hand": 0.38, "object:box": 0.57}).values()
    ) == pytest.approx(1.0)
    assert joint_label("r_shoulder_pitch") == "shoulder pitch [deg]" and PRACTICE_BUDGET == 200
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        assert browser.gui[browser.gui_uuid("Trials")]["value"] == PRACTICE_BUDGET
        actions = studio.lives[session.id].views[0].actions
        failed = {"id": "j", "status": "failed", "error": "InvalidInput: goal: out of reach, 0.1 m",
                  "trials": [], "best_trial": None}  # fmt: skip
        words = practice_words(failed)
        assert OUT_OF_REACH in words and "None" not in words and "Playing" not in words
        trials = [{"index": k, "reward": -10.0 + k, "success": k >= 2} for k in range(PRACTICE_BUDGET)]
        done = {"id": "k", "status": "done", "error": None, "trials": trials, "best_trial": len(trials) - 1}
        assert practice_words(done).startswith(f"Practice done: {len(trials)} trials.")
        assert "first at trial 3" in practice_words(done)
        _, rewards, best = curve_data([-5.0, -7.0, -2.0, -3.0])
        assert best.tolist() == [-5.0, -5.0, -2.0, -2.0] and rewards[1] == -7.0  # best so far rises
        actions.show_result({"success": False, "out_of_reach": True, "reached_distance": 0.119, "H": 4.1,
                             "method": "ds", "collided_with": []})  # fmt: skip
        browser.wait_until(lambda: OUT_OF_REACH in status_text(browser))
        assert "Cost H" not in status_text(browser) and "Missed" not in status_text(browser)


def test_layers_hide_colours_stay_and_the_camera_stays_above_the_table(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(3, seed=4)
        browser.wait_until(lambda: "/demonstrations/paths/path2" in browser.nodes, timeout=30.0)
        start = len(browser.messages)  # before the deletion: its redraw may come at once
        session.delete_demonstration(0)

        def colour_of(node: str) -> list[int]:
            message = browser.wait_for(
                lambda m: m.get("name") == node and m["type"] == "LineSegmentsMessage", start=start
            )
            return np.asarray(message["props"]["colors"]).reshape(-1, 3)[0].tolist()

        # #1 and #2 are drawn first and second now, in their own colours (not in #0's and #1's)
        assert colour_of("/demonstrations/paths/path0") == list(overlays.demo_colour(1))
        assert colour_of("/demonstrations/paths/path1") == list(overlays.demo_colour(2))
        browser.wait_until(lambda: "Delete #0" not in [e.get("label") for e in browser.gui.values()])
        assert {"Delete #1", "Delete #2"} <= {e.get("label") for e in browser.gui.values()}
        start = len(browser.messages)
        browser.set_gui_value("Demonstrations", False)  # the layer's checkbox
        browser.wait_for(
            lambda m: m["type"] == "SetSceneNodeVisibilityMessage" and m["name"] == "/demonstrations"
            and m["visible"] is False, start=start,
        )  # fmt: skip
        view = studio.lives[session.id].views[0]
        table = load_robot(session.robot).table_height
        below = ui_client._CAMERA.position[:2] + (table - 0.2,)
        browser.send(dataclasses.replace(ui_client._CAMERA, position=below))  # the user orbits under it
        wait_for(lambda: view.client.camera.position[2] >= table + ABOVE_TABLE - 1e-6)


def test_compare_says_a_sentence_for_every_method(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(2, seed=2)
        session.train(components=2)
        browser.set_gui_value("Trials", 4)
        browser.click_button("Compare methods")
        browser.wait_until(lambda: "Comparing the practice methods" in status_text(browser), timeout=60.0)
        browser.wait_until(lambda: "Compared the practice methods" in status_text(browser), timeout=120.0)
        words = status_text(browser)
        assert all(f"**{label}**:" in words for label in ("Taguchi", "NAC", "CMA-ES")), words


def test_a_demonstration_that_missed_is_listed_as_left_out_and_can_be_kept(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        browser.wait_until(lambda: HANDLE in browser.owners)
        hand = np.asarray(session.recording_state()["hand"])
        away = hand + [0.0, 0.08, 0.04]  # towards the robot's middle and up: away from the box
        browser.drag_node(HANDLE, np.linspace(hand, away, 16), rate_hz=20.0)
        wait_for(lambda: len(session.demonstrations) == 1)
        assert session.checks[0]["reached"] is False, session.checks[0]
        browser.wait_until(
            lambda: any("left out of training" in str(e.get("content")) for e in browser.gui.values())
        )
        browser.click_button(browser.wait_for_gui("Keep #0 anyway"))
        wait_for(lambda: session.checks[0]["keep"] is True)
        browser.wait_for_gui("Leave #0 out")


def test_a_weight_slider_reweights_the_trained_model_and_replans_an_alpha_method(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(3, seed=2)
        session.train(components=2)
        fitted = session.model
        method = browser.gui_uuid("Method")  # the default weighs the frames: gamma-ik (3.33-3.40)
        assert browser.gui[method]["value"] == "blends posture and hand path"
        browser.set_gui_value("Weight: hand path", 0.8)
        wait_for(lambda: session.model_info["alphas"]["hand"] == pytest.approx(0.8, abs=0.02), timeout=60.0)
        wait_for(lambda: len(session.reproductions) >= 1, timeout=90.0)  # re-planned without pressing Try it
        assert session.reproductions[-1]["method"] == "gamma-ik"
        assert session.model is not fitted and session.model_info["components"]  # re-weighted, not refitted
        first = np.asarray(session.reproduction(session.reproductions[-1]["id"])["hand_path"])
        browser.wait_until(lambda: "the taught model**, weighted" in status_text(browser), timeout=30.0)
        browser.set_gui_value("Weight: posture", 0.8)  # the plan changes with the weights
        wait_for(lambda: len(session.reproductions) >= 2, timeout=90.0)
        second = np.asarray(session.reproduction(session.reproductions[-1]["id"])["hand_path"])
        assert session.model_info["alphas"]["joints"] == pytest.approx(0.8, abs=0.02)
        assert np.max(np.linalg.norm(first - second, axis=1)) > 1e-3  # [m]
        before = len(session.reproductions)
        browser.set_gui_value("Method", "pulled to the box (learns by practice)")  # the DS ignores them
        browser.set_gui_value("Weight: posture", 0.5)
        wait_for(lambda: session.model_info["alphas"]["joints"] == pytest.approx(0.5, abs=0.02), timeout=60.0)
        time.sleep(1.0)
        assert len(session.reproductions) == before


def test_undo_brings_a_deleted_demonstration_back_in_its_colour(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(3, seed=4)
        browser.wait_for_gui("Delete #2", timeout=30.0)
        path = session.demonstrations[1].hand_path.copy()
        browser.click_button("Delete #1")
        wait_for(lambda: sorted(session.demonstrations) == [0, 2])
        browser.click_button(browser.wait_for_gui("Undo delete #1"))
        wait_for(lambda: sorted(session.demonstrations) == [0, 1, 2])
        np.testing.assert_array_equal(session.demonstrations[1].hand_path, path)  # the same one, same number
        assert session.deleted == {}
        browser.wait_until(lambda: "Undo delete #1" not in [e.get("label") for e in browser.gui.values()])
        assert {"Delete #0", "Delete #1", "Delete #2"} <= {e.get("label") for e in browser.gui.values()}
        start = len(browser.messages)
        session.delete_demonstration(0)  # the list redraws: #1 is drawn second, still in its own colour
        message = browser.wait_for(
            lambda m: m.get("name") == "/demonstrations/paths/path0" and m["type"] == "LineSegmentsMessage",
            start=start,
        )
        colour = np.asarray(message["props"]["colors"]).reshape(-1, 3)[0]
        assert colour.tolist() == list(overlays.demo_colour(1))
        browser.wait_for_gui("Undo delete #0")


def test_a_restored_demonstration_leaves_the_chosen_start(studio: StudioUI) -> None:
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        view = studio.lives[session.id].views[0]
        kinds: list[str] = []
        session.subscribe(lambda event: kinds.append(event.kind))
        session.auto_demonstrate(2, seed=3)
        browser.wait_for_gui("Delete #1", timeout=30.0)
        browser.click_button("New start")
        wait_for(lambda: view.actions.start_chosen)
        chosen = session.recording_state()["joint_angles"]
        browser.click_button("Delete #1")
        browser.click_button(browser.wait_for_gui("Undo delete #1"))
        wait_for(lambda: sorted(session.demonstrations) == [0, 1])
        browser.wait_until(lambda: "Undo delete #1" not in [e.get("label") for e in browser.gui.values()])
        assert kinds[-2:] == ["demonstration_deleted", "demonstration_restored"]
        assert view.actions.start_chosen  # an Undo moves nothing: Try it starts where the learner put the arm
        np.testing.assert_allclose(view.actions.start()["joint_angles"], chosen)
        for protocol, meets in ((StudioView, view), (TryIt, view.actions)):  # what the controllers are typed
            members = set(protocol.__annotations__) | {n for n in vars(protocol) if not n.startswith("_")}
            assert all(hasattr(meets, name) for name in members), members - set(dir(meets))


@pytest.fixture
def real_studio(tmp_path: Path) -> Iterator[StudioUI]:
    """The studio on the real reproduction and relearning (studio.arm.rollout), as ``studio serve`` runs."""
    manager = SessionManager(Store(tmp_path / "real"), recording=False)
    server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, server)
    ui.start()
    yield ui
    ui.close()
    server.stop()
    manager.close()


def test_try_it_after_a_successful_practice_plays_the_practised_motion(real_studio: StudioUI) -> None:
    with open_browser(real_studio) as browser:
        session = session_of(real_studio, browser)
        session.auto_demonstrate(3, seed=1)
        session.train(components=2)
        browser.set_gui_value("Method", "keeps what the demonstrations agree on")  # weighted too
        browser.click_button("Try it")
        wait_for(lambda: len(session.reproductions) == 1, timeout=90.0)
        assert session.reproductions[-1]["method"] == "constraint-ik"
        assert session.reproductions[-1]["played"] == "taught"
        browser.wait_until(lambda: "the taught model**, weighted" in status_text(browser), timeout=30.0)
        browser.set_gui_value("Trials", 3)
        browser.click_button("Let it practise")  # the DS already reaches the box: one trial, a success
        wait_for(lambda: session.list_jobs() and session.list_jobs()[-1]["status"] != "running", timeout=90.0)
        job = session.list_jobs()[-1]
        assert job["success"] and session.summary()["practice"]["applies"]
        browser.click_button("Try it")  # the method still says constraint IK, the practised motion plays
        wait_for(lambda: len(session.reproductions) == 2, timeout=90.0)
        played = session.reproductions[-1]
        assert played["method"] == "ds" and played["success"]
        assert played["played"] == f"practised: taguchi, job {job['id']}"
        browser.wait_until(
            lambda: f"the practised motion** (Taguchi, job {job['id']})" in status_text(browser), timeout=30.0
        )
        view = real_studio.lives[session.id].views[0]
        assert view.controls["method"].value == "keeps what the demonstrations agree on"  # as chosen
        browser.set_gui_value("Weight: hand path", 0.7)  # re-planned with the weights, the practice kept
        wait_for(lambda: len(session.reproductions) == 3, timeout=90.0)
        assert session.reproductions[-1]["method"] == "constraint-ik"
        assert session.reproductions[-1]["played"] == "taught"
        assert session.summary()["practice"]["applies"]
        browser.click_button("Try it")
        wait_for(lambda: len(session.reproductions) == 4, timeout=90.0)
        assert session.reproductions[-1]["played"] == played["played"]
    with open_browser(real_studio, f"/{real_studio.secret}/s/{session.id}") as reloaded:  # the chosen method
        session_of(real_studio, reloaded)
        method = reloaded.gui_uuid("Method")
        reloaded.wait_until(lambda: reloaded.gui[method]["value"] == "keeps what the demonstrations agree on")
