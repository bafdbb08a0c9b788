"""The moving parts of one session in the browser: the drag worker, the render loop and the live preview.

One :class:`SessionLive` per session, shared by every browser that shows it (the owner and its watchers).
Browser callbacks only write the latest drag target under a small lock (:meth:`drag_to`) or queue a command;
the worker thread applies them through the :class:`~studio.session.session.Session` (``set_target`` steps the
kinesthetic simulation, 4.6), reads the arm's body poses and pushes them to every view at up to
:data:`RATE_HZ` while something moves, and not at all when nothing does. A second thread recomputes the
reproduction while an object is dragged, always from the latest position (stale ones are dropped).
A reproduction is played back on the arm; one by an imitator robot is only drawn, the arm stays put.
"""

from __future__ import annotations

import functools
import logging
import queue
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from studio.exceptions import StudioError
from studio.session.job import Event
from studio.sim.drag import Follow
from studio.sim.scene import Scene
from studio.ui.plan import PLAN_METHOD, planning_model, preview_path

__all__ = ["PLAN_METHOD", "SessionLive", "View"]

_log = logging.getLogger(__name__)
RATE_HZ = 60.0
"""Render-loop rate while the arm moves [Hz]."""
SETTLE_TIME = 0.5
"""The arm keeps being simulated at least this long after the hand is let go [s], so it comes to rest..."""
SETTLE_MAX = 5.0
"""... and at most this long [s], when it has not come to rest before."""
STILL_SPEED = 0.005
"""The hand is at rest when it moves slower than this [m/s] for :data:`STILL_TICKS` ticks in a row."""
STILL_TICKS = 10
PLAYBACK_STEP = 0.02
"""Time between the points of a relearning trial's hand path when the best one is played [s]."""
MOVED = 1e-5
"""A body moved when its position changed by more than this [m]."""


class View(Protocol):
    """What :class:`SessionLive` drives in each browser (``studio.ui.studio.ClientView``)."""

    def show_poses(self, poses: dict[str, tuple[np.ndarray, np.ndarray]], hand: np.ndarray) -> None: ...
    def on_event(self, event: Event) -> None: ...
    def show_preview(self, hand_path: np.ndarray | None) -> None: ...
    def notify(self, title: str, body: str) -> None: ...
    def show_follow(self, follow: Follow) -> None: ...


class SessionLive:
    """Drag target, playback and render loop of one session; events fanned out to its views.

    Parameters
    ----------
    session : studio.session.session.Session
    rate_hz : float
        Render-loop rate while something moves.
    """

    def __init__(self, session: Any, rate_hz: float = RATE_HZ) -> None:
        self.session = session
        self.period = 1.0 / rate_hz
        self.views: list[View] = []
        self._views_lock = threading.Lock()
        self._target_lock = threading.Lock()
        self._target: np.ndarray | None = None
        self._held = False
        self._commands: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._playback: list[tuple[np.ndarray, float]] = []
        self._settle_until = 0.0
        self._settle_from = 0.0
        self._report, self._still = False, 0
        self._last_poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._last_hand: np.ndarray | None = None
        self._preview: Scene | None = None
        self._planning: tuple[Any, Any] = (None, None)
        self._preview_wake = threading.Event()
        self._stop = threading.Event()
        self.frames_sent = 0
        self.plan_method = PLAN_METHOD
        """The method the live plan follows: the owner's Try it method (``studio.ui.actions``)."""
        self.trials: dict[str, list[tuple[int, float, np.ndarray]]] = {}
        self._unsubscribe = session.subscribe(self._fan_out)
        self._threads = [
            threading.Thread(target=self._loop, name=f"studio-live-{session.id}", daemon=True),
            threading.Thread(target=self._preview_loop, name=f"studio-preview-{session.id}", daemon=True),
        ]
        for thread in self._threads:
            thread.start()

    # --- views ---------------------------------------------------------------------------------------------
    def attach(self, view: View) -> None:
        with self._views_lock:
            self.views.append(view)
        with self.session.lock:
            world = self.session.world()
            poses, hand = world.body_poses(), world.hand_position()
        view.show_poses(poses, hand)

    def detach(self, view: View) -> None:
        with self._views_lock:
            if view in self.views:
                self.views.remove(view)

    def detach_client(self, client_id: int) -> None:
        """Forget every view of the browser ``client_id`` (it disconnected)."""
        with self._views_lock:
            self.views = [
                v for v in self.views if getattr(v, "client", None) is None or v.client.client_id != client_id
            ]  # type: ignore[attr-defined]

    def _each(self) -> list[View]:
        with self._views_lock:
            return list(self.views)

    def _fan_out(self, event: Event) -> None:
        if event.kind == "trial":
            trials = self.trials.setdefault(event.data["job"], [])
            trials.append((int(event.data["index"]), float(event.data["reward"]), event.arrays["hand_path"]))
        elif event.kind == "reproduction" and not event.data.get("imitator"):
            # An imitator's hand path is drawn by the views; the session's own arm stays where it is.
            path, t = event.arrays["simulated_hand_path"], event.arrays["t"]
            self.play(path, t if len(t) == len(path) else PLAYBACK_STEP * np.arange(len(path)))
        elif event.kind == "job_done" and event.data.get("best_trial") is not None:
            best = [p for k, _, p in self.trials.get(event.data["id"], []) if k == event.data["best_trial"]]
            if best and len(best[0]) >= 2:
                self.play(best[0], PLAYBACK_STEP * np.arange(len(best[0])))
        for view in self._each():
            view.on_event(event)

    # --- inputs (cheap: safe from viser's event loop) ----------------------------------------------------
    def drag_to(self, position: Sequence[float]) -> None:
        """The latest hand target [m]; the worker applies it at its next tick.

        The target is copied: viser updates a gizmo's position array in place when the view moves the
        gizmo onto the hand, and a target aliasing it would follow the hand as it sags (the arm would sink).
        """
        with self._target_lock:
            self._target = np.array(position, dtype=float)
            self._held = True
            self._playback = []

    def let_go(self, report: bool = True) -> None:
        """The hand is released: the arm settles until it is at rest (between :data:`SETTLE_TIME` and
        :data:`SETTLE_MAX`); then, with ``report``, every view is told how well the hand followed
        (``View.show_follow``)."""
        with self._target_lock:
            self._held = False
            now = time.monotonic()
            self._settle_from, self._settle_until = now, now + SETTLE_MAX
            self._report, self._still = report, 0

    def command(self, action: Callable[[], None]) -> None:
        """Run ``action`` on the worker thread, in order with the drag targets."""
        self._commands.put(action)

    def play(self, hand_path: np.ndarray, t: np.ndarray) -> None:
        """Move the arm's hand along ``hand_path`` (T, 3) in real time (its time stamps ``t`` (T,) [s])."""
        steps = np.clip(np.diff(np.asarray(t, float), prepend=t[0]), 0.002, 0.2)
        with self._target_lock:
            self._playback = [
                (np.asarray(p, float), float(dt)) for p, dt in zip(hand_path, steps, strict=True)
            ]
            self._held = False

    def request_preview(self, scene: Scene) -> None:
        """Recompute the reproduction for ``scene`` (an object is dragged); only the latest request counts."""
        with self._target_lock:
            self._preview = scene
        self._preview_wake.set()

    # --- worker threads ----------------------------------------------------------------------------------
    def _loop(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            start = time.monotonic()
            while True:
                try:
                    action = self._commands.get_nowait()
                except queue.Empty:
                    break
                self._guarded(action)
            with self._target_lock:
                settling = not self._held and start < self._settle_until
                target, moving = self._target, self._held or settling
                if self._playback:
                    target, dt = self._playback.pop(0)
                    self._target, moving, settling = target, True, False
                else:
                    dt = min(max(start - last, 0.002), 0.1)
            last = start
            if moving and target is not None:
                before = self._last_hand
                self._guarded(functools.partial(self.session.set_target, target.tolist(), dt))
                self.push_poses()
                if settling:
                    self._settled(before, dt, start)
            time.sleep(max(0.0, self.period - (time.monotonic() - start)))

    def _settled(self, before: np.ndarray | None, dt: float, now: float) -> None:
        """After a settling tick: end the settling once the hand is at rest (or after :data:`SETTLE_MAX`)
        and report how well it followed."""
        moved = np.inf if before is None else float(np.linalg.norm(self._last_hand - before))
        with self._target_lock:
            self._still = self._still + 1 if moved < STILL_SPEED * dt else 0
            rest = self._still >= STILL_TICKS and now - self._settle_from >= SETTLE_TIME
            if not (rest or now + self.period >= self._settle_until):
                return
            self._settle_until, report, self._report = 0.0, self._report, False
        if report:
            with self.session.lock:
                follow = self.session.world().follow_report()
            for view in self._each():
                view.show_follow(follow)

    def push_poses(self, force: bool = False) -> None:
        """Send the arm's body poses to every view, if any body moved (or ``force``)."""
        with self.session.lock:
            world = self.session.world()
            poses, hand = world.body_poses(), world.hand_position()
        self._last_hand = hand
        old = self._last_poses
        changed = force or old.keys() != poses.keys()
        changed = changed or any(np.max(np.abs(poses[n][0] - old[n][0])) > MOVED for n in poses)
        if changed:
            self._last_poses = poses
            self.frames_sent += 1
            for view in self._each():
                view.show_poses(poses, hand)

    def _preview_loop(self) -> None:
        while not self._stop.is_set():
            if not self._preview_wake.wait(0.2):
                continue
            self._preview_wake.clear()
            with self._target_lock:
                scene, self._preview = self._preview, None
            if scene is None or self.session.model is None:
                continue
            self._guarded(functools.partial(self._show_preview, scene))

    def _show_preview(self, scene: Scene) -> None:
        if self._planning[0] is not self.session.model:
            self._planning = (self.session.model, planning_model(self.session))
        path = preview_path(self.session, scene, self._planning[1], self.plan_method)
        for view in self._each():
            view.show_preview(path)

    def _guarded(self, action: Callable[[], None]) -> None:
        try:
            action()
        except StudioError as error:
            for view in self._each():
                view.notify("That did not work", str(error))
        except Exception:  # The loop must survive anything, and say so.
            _log.exception("studio live worker of session %s", self.session.id)
            for view in self._each():
                view.notify("Something went wrong", "the studio logged the details; try again")

    def close(self) -> None:
        """Stop the threads and unsubscribe from the session."""
        self._stop.set()
        self._preview_wake.set()
        self._unsubscribe()
        for thread in self._threads:
            thread.join(timeout=2.0)
