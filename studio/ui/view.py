"""One browser's view of a session: the robot, the table's objects and the learning overlays, kept current
from the session's events (the view holds handles only; everything it draws is read from the session).

Drawn: the arm (:class:`~studio.ui.render.RobotView`, moved by the live worker), objects, demonstrations as
coloured hand paths, the hand frame's GMM as ellipsoids and its GMR mean as a tube (3.19-3.24), the current
reproduction (green when it succeeded), the live plan while an object is dragged, and the relearning trials
faded with the best so far highlighted (chapter 4).
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from studio.exceptions import StudioError
from studio.session.data import model_arrays
from studio.session.job import Event
from studio.sim.robot import load_robot
from studio.ui import render
from studio.ui.actions import Actions
from studio.ui.live import SessionLive
from studio.ui.panels import PLACE_LABELS, build_panels
from studio.ui.practise import Practising
from studio.ui.teach import Teaching

_log = logging.getLogger(__name__)
MAX_TRIAL_PATHS = 40
"""Trial paths drawn at once (the latest ones, and always the best)."""


def distinct(path: np.ndarray) -> np.ndarray:
    """``path`` (T, 3) without consecutive repeated points (a tube needs a direction at every point)."""
    path = np.asarray(path, dtype=float)
    return path[np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-6])]


def tube_radius(covariance: np.ndarray) -> np.ndarray:
    """A tube radius (T,) [m] from GMR covariances (T, 3, 3): the RMS standard deviation, clipped."""
    return np.clip(np.sqrt(np.trace(covariance, axis1=1, axis2=2) / 3.0), 0.003, 0.03)


class ClientView:
    """The scene and panel of one browser showing ``session`` (``watch``: read-only)."""

    def __init__(
        self, client: viser.ClientHandle, session: Any, live: SessionLive, watch: bool, manager: Any
    ) -> None:
        self.client, self.session, self.live, self.watch = client, session, live, watch
        self.manager = manager
        self.closed = False
        self.object_handles: dict[str, viser.BoxHandle] = {}
        with session.lock:
            summary = session.summary()
            q = session.world().joint_positions()
        self.recording = bool(summary["recording"])
        self.arm = load_robot(session.robot).arm(session.arm)
        self.robot_view = render.RobotView(client, load_robot(session.robot).mj_model)
        self.panels = build_panels(client.gui, self.arm.joint_names, self.arm.lower, self.arm.upper, q, watch)
        self.controls = self.panels.controls
        self.teaching = None if watch else Teaching(self)
        self.actions = Actions(self)
        self.actions.wire()
        self.practising = Practising(self)
        self.practising.wire()
        self._show_session_info()
        self.redraw_all()

    # --- helpers ------------------------------------------------------------------------------------------
    def notify(self, title: str, body: str) -> None:
        """A notification in this browser (errors are sentences saying what to do)."""
        self.client.add_notification(title, body, auto_close_seconds=8.0, color="red")

    def guarded(self, action: Callable[..., Any]) -> Callable[..., None]:
        """``action`` with every error turned into a notification and the status line (the page never
        freezes)."""

        @functools.wraps(action)
        def run(*args: Any, **kwargs: Any) -> None:
            try:
                action(*args, **kwargs)
            except StudioError as error:  # also in the status line, which stays until the next step
                field = getattr(error, "field", None)
                words = str(error).removeprefix(f"{field}: ")  # the sentence, without the field's name
                self.notify("That did not work", words)
                self.panels.status.content = f"**That did not work:** {words}"
            except Exception as error:  # A callback must never take the page down.
                _log.exception("studio callback %s", getattr(action, "__name__", action))
                self.notify("Something went wrong", f"{type(error).__name__}: {error}")

        return run

    def place_kind(self) -> str | None:
        return None if self.watch else PLACE_LABELS[self.controls["place"].value]

    def _show_session_info(self) -> None:
        sid, key = self.session.id, self.manager.watch_key(self.session.id)
        if self.watch:  # the id commands the session: a watcher sees only the watch link
            self.panels.session_info.content = (
                f"Watching a session, read-only · [reload link](/viser/w/{key}/)"
            )
            return
        self.panels.session_info.content = (
            f"Session `{sid}` (your session) · [reload link](/viser/s/{sid}/) · "
            f"[link to watch it, read-only](/viser/w/{key}/)"
        )

    # --- live ---------------------------------------------------------------------------------------------
    def show_poses(self, poses: dict[str, tuple[np.ndarray, np.ndarray]], hand: np.ndarray) -> None:
        self.robot_view.update_poses(poses)
        if self.teaching is not None:
            self.teaching.follow(hand)

    def show_preview(self, hand_path: np.ndarray | None) -> None:
        path = None if hand_path is None else distinct(hand_path)
        if path is None or len(path) < 2:
            self.client.scene.remove_by_name("/plan")
            return
        render.draw_tube(self.client, path, "/plan", radius=0.005, color=render.PLAN_COLOUR)

    def move_object(self, name: str, position: np.ndarray) -> None:
        for view in list(self.live.views):
            handle = view.object_handles.get(name)
            if handle is not None:
                handle.position = position

    def select_object(self, name: str) -> None:
        self.actions.select_object(name)

    # --- events -------------------------------------------------------------------------------------------
    def on_event(self, event: Event) -> None:
        if self.closed:  # replaced by a rebuilt view while this event was being fanned out
            return
        try:
            self._on_event(event)
        except Exception:  # A drawing error must not break the session's event bus.
            _log.exception("studio view: event %s", event.kind)

    def _on_event(self, event: Event) -> None:
        kind, data, arrays = event.kind, event.data, event.arrays
        if kind == "session_configured":
            self.actions.rebuild()
        elif kind == "scene_changed":
            self.draw_objects()
            if self.session.model is not None:  # the last result and practice were for the table as it was
                for name in ("/reproduction", "/trials"):
                    self.client.scene.remove_by_name(name)
                if not self.watch:
                    self.controls["result"].content = ""
                self.panels.status.content = (
                    "The table changed: the orange line is the path the robot plans now. Press **Try it** "
                    "to watch it."
                )
        elif kind == "preferences_changed" and "auto_record" in self.controls:
            self.controls["auto_record"].value = data["record_each_drag"]
        elif kind in ("demonstration_recorded", "demonstration_deleted"):
            if kind == "demonstration_recorded":  # the arm stands where the demonstration ended
                self.actions.start_chosen = False
            self.recording = False
            self.draw_demonstrations()
            self.actions.recording_changed()
        elif kind == "recording_started":
            self.recording = True
            self.actions.recording_changed()
        elif kind == "model_trained":
            self.draw_model(arrays)
            self.actions.show_learned(data)
        elif kind == "reproduction":
            self.actions.start_chosen = False  # the arm stands where the reproduction ended
            self.draw_reproduction(arrays["simulated_hand_path"], bool(data["success"]))
            self.client.scene.remove_by_name("/plan")
            self.actions.show_result(data)
        elif kind in ("job_started", "trial", "job_done"):
            self.practising.job_event(kind, data)
            if kind != "job_started":
                self.draw_trials(data.get("job") or data.get("id"), data.get("best_trial"))
            else:
                self.client.scene.remove_by_name("/trials")

    # --- drawing ------------------------------------------------------------------------------------------
    def redraw_all(self) -> None:
        self.draw_objects()
        self.draw_demonstrations()
        self.actions.recording_changed()  # the status and the Record buttons as the session has them
        with self.session.lock:
            model = self.session.model
            arrays = model_arrays(model, self.session.scene) if model is not None else None
            last = self.session.reproductions[-1] if self.session.reproductions else None
        if arrays is not None:
            self.draw_model(arrays)
            self.actions.show_learned(self.session.model_info)
        if last is not None:
            try:
                bundle, _ = self.session.store.load_array_bundle(
                    self.session.id, f"reproductions/{last['id']}.npz"
                )
                self.draw_reproduction(bundle["simulated_hand_path"], bool(last["success"]))
                self.actions.show_result(last)
            except StudioError:
                pass
        jobs = self.session.list_jobs()
        if jobs:  # its words replace the reproduction's when it is the newer
            newer = last is None or jobs[-1].get("created", 0.0) >= last.get("created", 0.0)
            self.practising.show_job(jobs[-1], words=newer)

    def draw_objects(self) -> None:
        objects = list(self.session.scene)
        self.object_handles = render.draw_objects(self.client, objects)
        if self.teaching is not None:
            self.teaching.objects_changed(objects)
        self.actions.objects_changed(objects)

    def draw_demonstrations(self) -> None:
        with self.session.lock:
            paths = [d.hand_path for _, d in sorted(self.session.demonstrations.items())]
        paths = [p for p in paths if len(p) >= 2]
        render.draw_paths(self.client, paths, "/demonstrations", thickness=0.004)
        self.actions.demonstrations_changed()

    def draw_model(self, arrays: dict[str, np.ndarray]) -> None:
        if "hand/means" not in arrays:
            return
        render.draw_ellipsoids(self.client, arrays["hand/means"], arrays["hand/covariances"], "/gmm")
        mean, cov = np.asarray(arrays["hand/gmr_mean"]), np.asarray(arrays["hand/gmr_cov"])
        keep = np.concatenate([[True], np.linalg.norm(np.diff(mean, axis=0), axis=1) > 1e-6])
        radius = tube_radius(cov[keep])
        render.draw_tube(self.client, mean[keep], "/gmr", radius=radius, color=(20, 60, 160), opacity=0.5)

    def draw_reproduction(self, hand_path: np.ndarray, success: bool) -> None:
        colour = render.SUCCESS_COLOUR if success else render.FAILURE_COLOUR
        self.client.scene.remove_by_name("/reproduction")
        path = distinct(hand_path)
        if len(path) >= 2:  # a tube, to stand out from the demonstrations
            render.draw_tube(self.client, path, "/reproduction", radius=0.008, color=colour)
        if not success and len(path):  # where it stopped, for a failure that ends soon after the start
            self.client.scene.add_icosphere(
                "/reproduction/end", radius=0.018, color=colour, position=path[-1]
            )

    def draw_trials(self, job: str | None, best: int | None) -> None:
        trials = self.live.trials.get(job or "", [])
        if not trials:
            return
        if best is None:
            best = max(trials, key=lambda trial: trial[1])[0]
        shown = trials[-MAX_TRIAL_PATHS:]
        indices = [index for index, _, _ in shown]
        if best is not None and best not in indices:
            shown = [next(t for t in trials if t[0] == best), *shown[1:]]
            indices = [index for index, _, _ in shown]
        paths = [path for _, _, path in shown if len(path) >= 2]
        if len(paths) != len(shown):
            return
        render.draw_trials(self.client, paths, indices.index(best) if best in indices else None)

    def close(self) -> None:
        self.closed = True
        self.live.detach(self)
