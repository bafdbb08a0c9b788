"""A fake browser for viser 1.1.1: a websocket client speaking the web client's protocol, for tests.

The wire format, read from ``viser/infra/_infra.py`` and ``viser/client/src``:

- the websocket subprotocol is ``viser-v<version>``; another version is closed with code 1002;
- client -> server: one binary frame per message, ``msgpack(message.as_serializable_dict())`` with ``type``;
- server -> client: one binary frame per batch: 8 bytes (little endian) msgpack length, 8 bytes compressed
  length, the zstd-compressed msgpack ``{"messages", "timestampSec", "binaryBufferLengths"}``, then the numpy
  buffers, each 8-byte aligned, that ``{"__binary_index", "dtype"}`` placeholders point to;
- the server treats a client as connected after its first ``ViewerCameraMessage`` (``on_client_connect``);
- nodes are scoped by ``owner`` ("" for ``server.scene``, the client id for ``client.scene``): interaction
  messages must echo the owner of the node they name, or no callback fires.

A reader thread decodes every frame (a client that stops reading stalls the server). Usage::

    browser = FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}")
    browser.drag_node("/hand", [(0.2, 0.0, 0.1), (0.2, 0.0, 0.05)])
    browser.set_gui_value("K", 4)
    browser.click_button("Train")
    browser.close()
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import msgspec
import numpy as np
import viser
import websockets.sync.client
import zstandard
from viser import _messages

Message = dict[str, Any]
_CAMERA = _messages.ViewerCameraMessage(
    wxyz=(1.0, 0.0, 0.0, 0.0), position=(1.5, 0.0, 0.8), fov=1.0, near=0.01, far=100.0,
    image_height=720, image_width=1280, look_at=(0.0, 0.0, 0.3), up_direction=(0.0, 0.0, 1.0),
)  # fmt: skip


def decode_frame(frame: bytes) -> list[Message]:
    """The messages of one server -> client frame, numpy placeholders replaced by arrays."""
    inner_size = int.from_bytes(frame[:8], "little")
    compressed_size = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(
        frame[16 : 16 + compressed_size], max_output_size=inner_size
    )
    payload = msgspec.msgpack.decode(inner)
    buffers, offset = [], 16 + compressed_size
    for length in payload["binaryBufferLengths"]:
        offset += (8 - offset % 8) % 8
        buffers.append(frame[offset : offset + length])
        offset += length

    def resolve(value: Any) -> Any:
        if isinstance(value, dict):
            if "__binary_index" in value and "dtype" in value:
                return np.frombuffer(buffers[value["__binary_index"]], dtype=np.dtype(value["dtype"]))
            return {k: resolve(v) for k, v in value.items()}
        if isinstance(value, list):
            return [resolve(v) for v in value]
        return value

    return [resolve(message) for message in payload["messages"]]


class FakeBrowser:
    """One viser client. Every decoded server message is appended to :attr:`messages`.

    Attributes
    ----------
    messages : list of dict
        Server messages received so far, in order, each with its ``type``.
    gui : dict of str to dict
        GUI elements by uuid: ``{"type", "label", "value", ...}``, kept current with ``GuiUpdateMessage``.
    nodes : dict of str to str
        Scene nodes the server has created and not removed: name -> message type.
    owners : dict of str to str
        Owner scope of each scene node name (see the module docstring).
    positions : dict of str to tuple
        Last position the server set for each scene node.
    listeners : list of callable
        Called on the reader thread with each message as it arrives (e.g. to time latencies).
    """

    def __init__(self, connection: websockets.sync.client.ClientConnection) -> None:
        self._connection = connection
        self._lock = threading.Condition()
        self.messages: list[Message] = []
        self.gui: dict[str, dict[str, Any]] = {}
        self.nodes: dict[str, str] = {}
        self.owners: dict[str, str] = {}
        self.positions: dict[str, tuple[float, ...]] = {}
        self.listeners: list[Callable[[Message], None]] = []
        self.closed = False
        self._reader = threading.Thread(target=self._read, name="fake-browser-reader", daemon=True)
        self._reader.start()

    @classmethod
    def connect(
        cls,
        url: str,
        *,
        origin: str | None = None,
        headers: dict[str, str] | None = None,
        timeout: float = 5.0,
    ) -> FakeBrowser:
        """Open ``url`` (``ws://host:port``) as viser's web client would and register with a camera."""
        connection = websockets.sync.client.connect(
            url,
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            origin=origin,  # type: ignore[arg-type]
            additional_headers=headers,
            open_timeout=timeout,
            max_size=None,
            compression=None,
        )
        browser = cls(connection)
        browser.send(_CAMERA)
        return browser

    def _read(self) -> None:
        try:
            for frame in self._connection:
                if isinstance(frame, bytes):
                    batch = decode_frame(frame)
                    for listener in self.listeners:
                        for message in batch:
                            listener(message)
                    with self._lock:
                        for message in batch:
                            self._track(message)
                        self.messages.extend(batch)
                        self._lock.notify_all()
        except websockets.exceptions.ConnectionClosed:
            pass
        finally:
            with self._lock:
                self.closed = True
                self._lock.notify_all()

    def _track(self, message: Message) -> None:
        kind = message["type"]
        if kind.startswith("Gui") and "props" in message and "uuid" in message:
            self.gui[message["uuid"]] = {"type": kind, "value": message.get("value"), **message["props"]}
        elif kind == "GuiUpdateMessage" and message["uuid"] in self.gui:
            self.gui[message["uuid"]].update(message["updates"])
        elif kind == "GuiRemoveMessage":
            self.gui.pop(message["uuid"], None)
        elif "props" in message and "name" in message and not message.get("virtual", False):
            self.nodes[message["name"]] = kind
            if message["owner"] or message["name"] not in self.owners:
                self.owners[message["name"]] = message["owner"]
        elif kind == "RemoveSceneNodeMessage":
            name = message["name"]
            for node in [n for n in self.nodes if n == name or n.startswith(name + "/")]:
                del self.nodes[node]
        elif kind == "SetPositionMessage":
            self.positions[message["name"]] = tuple(message["position"])

    def send(self, message: _messages.Message) -> None:
        """Send one viser message as the web client does."""
        self._connection.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def wait_for(self, predicate: Callable[[Message], bool], timeout: float = 30, start: int = 0) -> Message:
        """The first message from index ``start`` on that satisfies ``predicate``; TimeoutError after
        ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while True:
                for message in self.messages[start:]:
                    if predicate(message):
                        return message
                start = len(self.messages)
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.closed:
                    raise TimeoutError(
                        f"no matching message within {timeout} s ({len(self.messages)} received)"
                    )
                self._lock.wait(remaining)

    def wait_until(self, condition: Callable[[], bool], timeout: float = 30.0) -> None:
        """Wait until ``condition()`` (evaluated on this client's state after each batch) is true."""
        with self._lock:
            if not self._lock.wait_for(lambda: condition() or self.closed, timeout) or not condition():
                raise TimeoutError(f"condition not met within {timeout} s ({len(self.messages)} received)")

    def wait_for_gui(self, label: str, timeout: float = 30.0) -> str:
        """The uuid of the GUI element labelled ``label``, once the server has sent it."""
        self.wait_for(lambda m: m.get("props", {}).get("label") == label and "uuid" in m, timeout)
        return self.gui_uuid(label)

    def gui_uuid(self, label_or_uuid: str) -> str:
        """The uuid of a GUI element given its uuid or its (unique) label."""
        with self._lock:
            if label_or_uuid in self.gui:
                return label_or_uuid
            found = [uuid for uuid, element in self.gui.items() if element.get("label") == label_or_uuid]
        if len(found) != 1:
            raise KeyError(f"{len(found)} GUI elements labelled {label_or_uuid!r}")
        return found[0]

    def set_gui_value(self, label_or_uuid: str, value: Any) -> None:
        """Change a slider, number, checkbox, dropdown, text or vector input, as a user would."""
        value = tuple(value) if isinstance(value, list | np.ndarray) else value
        self.send(_messages.GuiUpdateMessage(self.gui_uuid(label_or_uuid), {"value": value}))

    def click_button(self, label_or_uuid: str) -> None:
        """Click a button."""
        self.send(_messages.GuiUpdateMessage(self.gui_uuid(label_or_uuid), {"value": True}))

    def send_drag(
        self,
        name: str,
        position: Sequence[float],
        phase: str = "update",
        wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    ) -> None:
        """Drag the transform control ``name``: ``phase`` "start" grabs it, "update" moves it to
        ``position`` (in its parent frame), "end" lets go (after a last update to ``position``)."""
        owner = self.owners.get(name, "")
        if phase not in ("start", "update", "end"):
            raise ValueError(f"phase: {phase!r}, expected 'start', 'update' or 'end'")
        if phase == "start":
            self.send(_messages.TransformControlsDragStartMessage(name, owner))
        pose = (tuple(float(w) for w in wxyz), tuple(float(p) for p in position))
        self.send(_messages.TransformControlsUpdateMessage(name, *pose, owner))  # type: ignore[arg-type]
        if phase == "end":
            self.send(_messages.TransformControlsDragEndMessage(name, owner))

    def drag(self, name: str, path: Sequence[Sequence[float]], rate_hz: float = 20.0) -> None:
        """Drag a transform control along ``path`` (T, 3) at the browser's rate (about 20 Hz)."""
        for k, position in enumerate(path):
            self.send_drag(name, position, "start" if k == 0 else "end" if k == len(path) - 1 else "update")
            time.sleep(1.0 / rate_hz)

    def send_node_drag(
        self, name: str, start_position: Sequence[float], end_position: Sequence[float], phase: str
    ) -> None:
        """A pointer drag on a scene node with ``on_drag`` (left button, no modifier)."""
        self.send(
            _messages.SceneNodeDragMessage(
                phase=phase,
                name=name,
                instance_index=None,
                start_position=tuple(start_position),
                start_screen_pos=(0.5, 0.5),
                end_position=tuple(end_position),
                end_screen_pos=(0.5, 0.5),
                button="left",
                modifier=None,
                owner=self.owners.get(name, ""),
            )  # fmt: skip
        )

    def drag_node(self, name: str, path: Sequence[Sequence[float]], rate_hz: float = 20.0) -> None:
        """Drag the scene node ``name`` with the mouse: grab it at ``path[0]`` and move the cursor along
        ``path`` (T, 3) at the browser's rate (about 20 Hz), then let go."""
        for k, position in enumerate(path):
            phase = "start" if k == 0 else "end" if k == len(path) - 1 else "update"
            self.send_node_drag(name, path[0], position, phase)
            time.sleep(1.0 / rate_hz)

    def click_scene(self, ray_origin: Sequence[float], ray_direction: Sequence[float]) -> None:
        """A click in the 3-D view (``server.scene.on_click()``), as a ray in the world frame."""
        self.send(
            _messages.ScenePointerMessage(
                event_type="click",
                ray_origin=tuple(ray_origin),
                ray_direction=tuple(ray_direction),
                screen_pos=((0.5, 0.5),),
                modifier=None,
            )  # fmt: skip
        )

    def close(self) -> None:
        """Disconnect (the server fires its disconnect callbacks) and stop the reader."""
        self._connection.close()
        self._reader.join(timeout=5.0)

    def __enter__(self) -> FakeBrowser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
