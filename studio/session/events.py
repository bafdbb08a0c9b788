"""Events of a session: what every command emits to its subscribers (the API's event stream, the browser
studio, the Rerun recorder), and how an event is drawn in the session's recording."""

from __future__ import annotations

import logging
import threading
import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.session.replay import arm_motion, matching_arm

if TYPE_CHECKING:
    from studio.store.record import Recorder

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Event:
    """Something that happened in a session.

    Attributes
    ----------
    kind : str
        ``session_configured``, ``scene_changed``, ``demonstration_recorded``, ``demonstration_deleted``,
        ``demonstration_restored`` (an undone deletion: the same payload as a recording, nothing moved),
        ``recording_started``, ``model_trained``, ``reproduction``, ``job_started``, ``trial``, ``job_done``.
    session : str
        Session id.
    data : dict
        JSON-safe payload (what the API's event stream sends).
    arrays : mapping of str to ndarray
        Trajectories for the 3-D view and the recorder (not sent over the event stream).
    time : float
        Wall clock [s since the epoch].
    """

    kind: str
    session: str
    data: dict[str, Any]
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    time: float = field(default_factory=time.time)


Subscriber = Callable[[Event], None]


class EventBus:
    """Callbacks called, in subscription order, with every event; a failing callback is logged and kept."""

    def __init__(self) -> None:
        self._subscribers: list[Subscriber] = []
        self._lock = threading.Lock()

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        """Add ``callback``; return a function that removes it."""
        with self._lock:
            self._subscribers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)

        return unsubscribe

    def count(self) -> int:
        """How many callbacks are subscribed."""
        with self._lock:
            return len(self._subscribers)

    def emit(self, event: Event) -> None:
        """Call every subscriber with ``event`` (from the calling thread; they must not block)."""
        with self._lock:
            subscribers = list(self._subscribers)
        for callback in subscribers:
            try:
                callback(event)
            except Exception:
                _log.exception("event subscriber failed on %s", event.kind)


_ROBOTS: weakref.WeakKeyDictionary[Recorder, str] = weakref.WeakKeyDictionary()
"""The robot of each recording, as its last ``session_configured`` event named it: for the events that
do not name theirs (a recording rebuilt from an archive's files)."""


def _record_arm(
    recorder: Recorder,
    owner: str,
    name: object,
    robot: str | None,
    joint_names: Sequence[str],
    t: Any,
    q: Any,
) -> None:
    """The arm replaying joint angles ``q`` (T, n), when ``robot`` has an arm of these joints (best effort,
    as all recording: a failure is logged)."""
    try:
        arm = None if robot is None else matching_arm(robot, joint_names)
        if arm is not None and len(t):
            recorder.log_arm(owner, name, arm_motion(arm, np.asarray(t), np.asarray(q)))
    except Exception:
        _log.exception("Rerun: cannot replay the arm of %s %s", owner, name)


def record_event(recorder: Recorder, event: Event) -> None:
    """Log ``event`` in the session's Rerun recording (a subscriber of every session). A command's event is
    written to the file before this returns, so what a command acknowledges is in the recording even if the
    process dies next (a trial is not waited for: its job's files hold it)."""
    data, arrays = event.data, event.arrays
    if event.kind != "trial":
        recorder.log_command(f"{event.kind}: {_brief(data)}")
    robot = data.get("robot") or _ROBOTS.get(recorder)  # whose arm replays it
    if event.kind == "session_configured":
        _ROBOTS[recorder] = data["robot"]
    elif event.kind == "scene_changed":
        recorder.log_scene(data["objects"])
    elif event.kind in ("demonstration_recorded", "demonstration_restored"):  # drawn again when restored
        recorder.log_demonstration(
            data["index"], arrays["t"], data["joint_names"], arrays["joint_angles"], arrays["hand_path"]
        )
        q, names = arrays["joint_angles"], data["joint_names"]
        _record_arm(recorder, "demonstrations", data["index"], robot, names, arrays["t"], q)
    elif event.kind == "model_trained":
        for frame in (key.removesuffix("/means") for key in arrays if key.endswith("/means")):
            recorder.log_gmm(frame, arrays[f"{frame}/means"], arrays[f"{frame}/covariances"])
            recorder.log_gmr(frame, arrays["t"], arrays[f"{frame}/gmr_mean"], arrays[f"{frame}/gmr_cov"])
    elif event.kind == "reproduction":
        name = f"{data['id']}-{data['method']}"
        recorder.log_reproduction(
            name,
            arrays["t"],
            arrays["simulated_hand_path"],
            arrays["joint_angles"],
            data["success"],
            data["H"],
            data["joint_names"],
        )
        _record_arm(
            recorder, "reproductions", name, robot, data["joint_names"], arrays["t"], arrays["joint_angles"]
        )
    elif event.kind == "trial":
        recorder.log_trial(data["job"], data["index"], data["reward"], data["success"], arrays["hand_path"])
    if event.kind != "trial":
        recorder.flush()


def _brief(data: Mapping[str, Any]) -> str:
    keys = ("id", "index", "method", "status", "reason", "success", "H", "best_reward", "trials")
    parts = []
    for key in keys:
        value = data.get(key)
        if isinstance(value, list):
            value = len(value)
        if value is not None:
            parts.append(f"{key}={value:.4g}" if isinstance(value, float) else f"{key}={value}")
    return ", ".join(parts)
