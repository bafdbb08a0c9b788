"""One browser's view of a session: the robot, the table's objects and the learning overlays, kept current
from the session's events (the view holds handles only; everything it draws is read from the session).

Drawn (:mod:`studio.ui.overlays`, in layers the panel can hide): the arm (``render.RobotView``, moved by
the live worker; an imitator robot in its place while it reproduces, :mod:`studio.ui.imitator_body`), the
objects, the demonstrations as hand paths in their own colours, the hand frame's GMM as ellipsoids and its
GMR mean as a tube (3.19-3.24), the live plan while an object is dragged and the last reproduction (green
when it succeeded), and the practice trials faded with the best highlighted (chapter 4), only the best and
the latest few. The camera frames the robot's upper body, the teaching arm and the
objects (:mod:`studio.ui.camera`).
"""

from __future__ import annotations

import functools
import logging
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from studio.exceptions import StudioError
from studio.session.data import model_arrays
from studio.session.job import Event
from studio.sim.drag import Follow
from studio.sim.robot import load_robot
from studio.ui import overlays, render
from studio.ui.actions import Actions
from studio.ui.camera import Camera
from studio.ui.demo_list import DemoList
from studio.ui.imitator_body import ImitatorBody
from studio.ui.live import SessionLive
from studio.ui.panels import LAYER_LABELS, PLACE_LABELS, build_panels
from studio.ui.practise import Practising
from studio.ui.teach import Teaching
from studio.ui.verdict import judge
from studio.ui.wording import follow_words

_log = logging.getLogger(__name__)
_FIELD = re.compile(r"^[\w.\[\]/-]+: ")
"""The field name a studio error starts with (``robot/arm: ...``), left out of the sentence shown."""


class ClientView:
    """The scene and panel of one browser showing ``session`` (``watch``: read-only)."""

    def __init__(
        self, client: viser.ClientHandle, session: Any, live: SessionLive, watch: bool, manager: Any
    ) -> None:
        self.client, self.session, self.live, self.watch = client, session, live, watch
        self.manager = manager
        self.closed = False
        self.object_nodes: dict[str, overlays.ObjectNodes] = {}
        self.trial_lines: list[viser.LineSegmentsHandle] = []
        """The practice trials drawn now."""
        with session.lock:
            summary = session.summary()
            q = session.world().joint_positions()
        self.recording = bool(summary["recording"])
        robot = load_robot(session.robot)
        self.arm = robot.arm(session.arm)
        self.robot_view = render.RobotView(client, robot.mj_model)
        self.imitator_body = ImitatorBody(self)
        self.layers = overlays.add_layers(client)
        self.panels = build_panels(client.gui, self.arm.joint_names, self.arm.lower, self.arm.upper, q, watch)
        self.controls = self.panels.controls
        self.camera = Camera(client, self.framed_points, session.arm, robot.table_height)
        self.demo_list = DemoList(
            client.gui, self.panels.demo_folder,
            None if watch else self.guarded(lambda k: self.session.delete_demonstration(k)),
            None if watch else self.guarded(lambda k, v: self.session.keep_demonstration(k, v)),
            None if watch else self.guarded(lambda k: self.session.restore_demonstration(k)),
        )  # fmt: skip
        self.teaching = None if watch else Teaching(self)
        self.actions = Actions(self)
        self.actions.wire()
        self.practising = Practising(self)
        self.practising.wire()
        self._wire_view()
        self._show_session_info()
        self.redraw_all()
        self.camera.show("Reset")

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
                words = _FIELD.sub("", str(error))  # the sentence, without the field's name
                self.notify("That did not work", words)
                self.panels.status.content = f"**That did not work:** {words}"
            except Exception as error:  # A callback must never take the page down.
                _log.exception("studio callback %s", getattr(action, "__name__", action))
                self.notify("Something went wrong", f"{type(error).__name__}: {error}")

        return run

    def place_kind(self) -> str | None:
        return None if self.watch else PLACE_LABELS[self.controls["place"].value]

    def framed_points(self) -> np.ndarray:
        """What the camera frames: the robot's bodies above the table (its upper body and arms) and every
        object's corners."""
        with self.session.lock:
            world = self.session.world()
            bodies = np.array([p for p, _ in world.body_poses().values()])
            objects = list(self.session.scene)
        table = load_robot(self.session.robot).table_height
        points = [bodies[bodies[:, 2] > table - 0.02]]
        for o in objects:
            corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
            points.append(o.position + corners * o.half_size)
        return np.vstack(points)

    def _wire_view(self) -> None:
        c = self.controls
        c["camera"].on_click(self.guarded(lambda event: self.camera.show(event.target.value)))
        for layer in LAYER_LABELS:
            box = c[f"layer:{layer}"]
            box.on_update(lambda _, layer=layer, box=box: setattr(self.layers[layer], "visible", box.value))
        c["trials_drawn"].on_update(self.guarded(lambda _: self.draw_trials(self.practising.shown_job, None)))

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

    def rebuild(self) -> None:
        """The robot or arm changed: draw everything again for the new one."""
        self.close()
        self.client.scene.reset()
        self.client.gui.reset()
        self.live.attach(ClientView(self.client, self.session, self.live, self.watch, self.manager))

    # --- live ---------------------------------------------------------------------------------------------
    def show_poses(self, poses: dict[str, tuple[np.ndarray, np.ndarray]], hand: np.ndarray) -> None:
        self.robot_view.update_poses(poses)
        self.imitator_body.demonstrator_moved(hand)
        if self.teaching is not None:
            self.teaching.follow(hand)

    def show_follow(self, follow: Follow) -> None:
        """The hand came to rest after a drag: say why when it stopped short of where it was pulled."""
        self.panels.note.content = follow_words(follow)

    def show_preview(self, hand_path: np.ndarray | None) -> None:
        path = None if hand_path is None else overlays.distinct(hand_path)
        if path is None or len(path) < 2:
            self.client.scene.remove_by_name("/plan/live")
            return
        overlays.draw_tube(self.client, path, "/plan/live", radius=0.005, color=overlays.PLAN_COLOUR)

    def move_object(self, name: str, position: np.ndarray) -> None:
        for view in list(self.live.views):
            nodes = getattr(view, "object_nodes", {}).get(name)
            if nodes is not None:
                nodes[0].position = position

    def select_object(self, name: str) -> None:
        self.actions.select_object(name)

    def show_handle(self, visible: bool) -> None:
        """Show or hide the ball on the hand (hidden while the imitator stands in the demonstrator's
        place)."""
        if self.teaching is not None:
            self.teaching.handle.visible = visible

    # --- events -------------------------------------------------------------------------------------------
    def on_event(self, event: Event) -> None:
        if self.closed:  # replaced by a rebuilt view while this event was being fanned out
            return
        try:
            self.imitator_body.on_event(event)
            self._on_event(event)
        except Exception:  # A drawing error must not break the session's event bus.
            _log.exception("studio view: event %s", event.kind)

    def _on_event(self, event: Event) -> None:
        kind, data, arrays = event.kind, event.data, event.arrays
        if kind == "session_configured":
            self.rebuild()
        elif kind == "scene_changed":
            self.draw_objects()
            if self.session.model is not None:  # the last result and practice were for the table as it was
                for name in ("/plan/reproduction", "/trials/paths"):
                    self.client.scene.remove_by_name(name)
                if not self.watch:
                    self.controls["result"].content = ""
                self.panels.status.content = "The table changed. Press **Try it** to see what it does now."
        elif kind == "preferences_changed" and "auto_record" in self.controls:
            self.controls["auto_record"].value = data["record_each_drag"]
        elif kind == "demonstration_kept":
            self.draw_demonstrations()
        elif kind in ("demonstration_recorded", "demonstration_deleted", "demonstration_restored"):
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
            self.client.scene.remove_by_name("/plan/live")
            self.actions.show_result(data)
        elif kind in ("job_started", "trial", "job_done"):
            self.practising.job_event(kind, data)
            if kind != "job_started":
                self.draw_trials(data.get("job") or data.get("id"), data.get("best_trial"))
            else:
                self.client.scene.remove_by_name("/trials/paths")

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
                self.imitator_body.show_record(last, bundle)
                self.actions.show_result(last)
            except StudioError:
                pass
        jobs = self.session.list_jobs()
        if jobs:  # its words replace the reproduction's when it is the newer
            newer = last is None or jobs[-1].get("created", 0.0) >= last.get("created", 0.0)
            self.practising.show_job(jobs[-1], words=newer)

    def draw_objects(self) -> None:
        objects = list(self.session.scene)
        self.object_nodes = overlays.draw_objects(self.client, objects)
        if self.teaching is not None:
            self.teaching.objects_changed(objects, self.object_nodes)
        self.actions.objects_changed(objects)

    def draw_demonstrations(self) -> None:
        with self.session.lock:
            demos = sorted(self.session.demonstrations.items())
            task, scene = self.session.task, self.session.scene
            checks = dict(getattr(self.session, "checks", {}))
            deleted = list(getattr(self.session, "deleted", {}))  # in the order of deletion
        judged = [(k, d, judge(d, task, scene, checks.get(k))) for k, d in demos]
        shown = [(k, d) for k, d, _ in judged if len(d.hand_path) >= 2]
        overlays.draw_paths(
            self.client, [d.hand_path for _, d in shown], "/demonstrations/paths",
            colors=[overlays.demo_colour(k) for k, _ in shown], thickness=0.004,
        )  # fmt: skip
        self.demo_list.show(judged, deleted[-1] if deleted else None)

    def draw_model(self, arrays: dict[str, np.ndarray]) -> None:
        overlays.draw_model(self.client, arrays)

    def draw_reproduction(self, hand_path: np.ndarray, success: bool) -> None:
        overlays.draw_reproduction(self.client, hand_path, success)

    def draw_trials(self, job: str | None, best: int | None) -> None:
        trials = self.live.trials.get(job or "", [])
        shown = overlays.shown_trials(trials, best, int(self.controls["trials_drawn"].value))
        if not shown or any(len(path) < 2 for _, _, path in shown):
            return
        if best is None:
            best = max(trials, key=lambda trial: trial[1])[0]
        indices = [index for index, _, _ in shown]
        paths = [path for _, _, path in shown]
        self.trial_lines = overlays.draw_trials(
            self.client, paths, indices.index(best) if best in indices else None
        )

    def close(self) -> None:
        self.closed = True
        self.imitator_body.stop()
        self.live.detach(self)
