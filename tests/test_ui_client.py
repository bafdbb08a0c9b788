"""The fake browser (tests/ui_client.py) drives a real ViserServer: drags, sliders, buttons, clicks."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import numpy as np
import pytest
import viser
from ui_client import FakeBrowser


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


class Recorder:
    """Collects callback events from viser's thread pool and lets the test wait for them."""

    def __init__(self) -> None:
        self.events: list[tuple] = []
        self._changed = threading.Condition()

    def add(self, *event: object) -> None:
        with self._changed:
            self.events.append(event)
            self._changed.notify_all()

    def wait(self, count: int, timeout: float = 30.0) -> list[tuple]:
        with self._changed:
            assert self._changed.wait_for(lambda: len(self.events) >= count, timeout), self.events
            return list(self.events)


def test_connect_registers_a_client_and_receives_the_scene(server: viser.ViserServer) -> None:
    server.scene.add_box("/table", dimensions=(0.4, 0.7, 0.02), position=(0.3, 0.0, 0.29))
    connected = Recorder()
    server.on_client_connect(lambda client: connected.add(client.client_id))
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        assert len(connected.wait(1)) == 1
        box = browser.wait_for(lambda m: m["type"] == "BoxMessage" and m["name"] == "/table")
        assert box["props"]["dimensions"] == pytest.approx([0.4, 0.7, 0.02])
        assert browser.owners["/table"] == ""


def test_drag_moves_the_transform_control_on_the_server(server: viser.ViserServer) -> None:
    handle = server.scene.add_transform_controls("/hand", scale=0.1, disable_rotations=True)
    seen = Recorder()
    handle.on_update(lambda event: seen.add(event.phase, tuple(event.target.position)))
    path = np.array([[0.20, -0.10, 0.40], [0.22, -0.08, 0.38], [0.25, -0.05, 0.35], [0.30, 0.00, 0.33]])
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        browser.wait_for(lambda m: m.get("name") == "/hand")
        browser.drag("/hand", path, rate_hz=100.0)
        events = seen.wait(1 + len(path) + 1)  # start, one update per point, end
    phases = [phase for phase, _ in events]
    assert phases[0] == "start" and phases[-1] == "end"
    assert phases.count("update") == len(path)
    updates = sorted(position for phase, position in events if phase == "update")  # thread pool: any order
    assert np.allclose(updates, sorted(map(tuple, path)))
    np.testing.assert_allclose(handle.position, path[-1])


def test_client_scoped_control_needs_the_client_owner(server: viser.ViserServer) -> None:
    seen = Recorder()

    def on_connect(client: viser.ClientHandle) -> None:
        control = client.scene.add_transform_controls("/mine", scale=0.1)
        control.on_update(lambda event: seen.add(event.phase, event.client_id))

    server.on_client_connect(on_connect)
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        browser.wait_for(lambda m: m.get("name") == "/mine" and m["type"] == "TransformControlsMessage")
        assert browser.owners["/mine"] != ""
        browser.send_drag("/mine", (0.1, 0.2, 0.3), "start")
        events = seen.wait(2)
    assert [phase for phase, _ in events] == ["start", "update"]


def test_slider_dropdown_and_button_fire_their_callbacks(server: viser.ViserServer) -> None:
    slider = server.gui.add_slider("alpha", min=0.0, max=1.0, step=0.01, initial_value=0.5)
    dropdown = server.gui.add_dropdown("robot", options=("hoap3", "hoap2", "robota2"), initial_value="hoap3")
    button = server.gui.add_button("Train")
    seen = Recorder()
    slider.on_update(lambda event: seen.add("slider", event.target.value))
    dropdown.on_update(lambda event: seen.add("dropdown", event.target.value))
    button.on_click(lambda event: seen.add("button", event.client_id))
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        assert browser.gui[browser.wait_for_gui("Train")]["type"] == "GuiButtonMessage"
        browser.set_gui_value("alpha", 0.75)
        browser.set_gui_value("robot", "robota2")
        browser.click_button("Train")
        events = seen.wait(3)
    assert sorted(kind for kind, _ in events) == ["button", "dropdown", "slider"]
    assert slider.value == pytest.approx(0.75)
    assert dropdown.value == "robota2"


def test_server_updates_reach_the_fake_browser(server: viser.ViserServer) -> None:
    progress = server.gui.add_progress_bar(0.0)
    frame = server.scene.add_frame("/robot/body1", show_axes=False)
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        uuid = browser.wait_for(lambda m: m["type"] == "GuiProgressBarMessage")["uuid"]
        start = len(browser.messages)
        progress.value = 40.0
        frame.position = (0.1, 0.2, 0.3)
        browser.wait_for(
            lambda m: m["type"] == "SetPositionMessage" and m["name"] == "/robot/body1", start=start
        )
        browser.wait_for(lambda m: m["type"] == "GuiUpdateMessage" and m["uuid"] == uuid, start=start)
        assert browser.positions["/robot/body1"] == pytest.approx((0.1, 0.2, 0.3))
        assert browser.gui[uuid]["value"] == pytest.approx(40.0)


def test_scene_click_gives_a_ray(server: viser.ViserServer) -> None:
    seen = Recorder()

    @server.scene.on_click()
    def _(event: viser.ScenePointerEvent) -> None:
        seen.add(tuple(event.ray_origin), tuple(event.ray_direction))

    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        browser.wait_for(lambda m: m["type"] == "ScenePointerEnableMessage")
        browser.click_scene((1.0, 0.0, 1.0), (-0.6, 0.0, -0.8))
        ((origin, direction),) = seen.wait(1)
    assert origin == pytest.approx((1.0, 0.0, 1.0)) and direction == pytest.approx((-0.6, 0.0, -0.8))


def test_a_wrong_version_is_refused(server: viser.ViserServer) -> None:
    import websockets.sync.client

    with websockets.sync.client.connect(
        f"ws://127.0.0.1:{server.get_port()}", subprotocols=["viser-v0.0.0"]
    ) as connection:
        with pytest.raises(websockets.exceptions.ConnectionClosed) as closed:
            connection.recv(timeout=5.0)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1002
