"""The panel's teaching, scene, learning and session controls wired to the session's commands, and kept
current from its events (the Practise tab is :mod:`studio.ui.practise`).

Every callback goes through :meth:`ClientView.guarded` (errors become notifications). Commands that touch
the simulation run on the live worker (in order with the drag); the others run on viser's thread pool.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.session.practice import PRACTISED_METHOD, TAUGHT
from studio.session.session import IMITATOR_METHODS
from studio.session.teaching_summary import ALPHA_METHODS
from studio.sim.scene import SceneObject
from studio.tasks.lessons import get_lesson
from studio.ui.bic_chart import show_bic
from studio.ui.panels import (
    COMPONENT_OPTIONS,
    DEG,
    IMITATOR_LABELS,
    METHOD_LABELS,
    ROBOT_LABELS,
    TASK_LABELS,
    frame_words,
    normalised,
    plural,
    relative_weights,
)
from studio.ui.verdict import goal_noun
from studio.ui.view_protocol import StudioView
from studio.ui.wording import label_of, played_words, result_words, task_hint, variant_words


class Actions:
    """Callbacks of one :class:`~studio.ui.view.ClientView`'s controls."""

    def __init__(self, view: StudioView) -> None:  # a studio.ui.view.ClientView
        self.view, self.session, self.live = view, view.session, view.live
        self.c = view.controls
        self._normalising = False
        self._hand_closed = False
        self.starts = 0
        self.start_chosen = False
        """Whether the arm stands where the learner put it (New start, the joint sliders) rather than where a
        demonstration or a reproduction left it (over the box): :meth:`start`."""
        self.tried, self.tried_from = False, None
        """Whether Try it ran since the start was chosen, and from where: Practise starts there too."""

    def wire(self) -> None:
        self.view.panels.hint = task_hint(self.session.task)
        if self.view.watch:
            return
        c, g = self.c, self.view.guarded
        c["record"].on_click(lambda _: self.live.command(g(self.session.start_recording)))
        c["stop"].on_click(lambda _: self.live.command(g(self.session.stop_recording)))
        c["new_start"].on_click(lambda _: self.live.command(g(self.new_start)))
        c["auto_record"].value = self.session.record_each_drag
        c["auto_record"].on_update(g(lambda _: self.session.set_record_each_drag(c["auto_record"].value)))
        c["auto"].on_click(g(lambda _: self.show_me(4)))
        c["hand"].on_click(lambda _: self.live.command(g(self.toggle_hand)))
        for slider in c["joints"]:
            slider.on_update(g(lambda event: event.client is not None and self.joints_moved()))
        c["robot"].value = label_of(ROBOT_LABELS, self.session.robot)
        c["arm"].value = self.session.arm
        c["task"].value = label_of(TASK_LABELS, self.session.task)
        lesson = get_lesson(self.session.task) if self.session.task else None
        variants = lesson.variants if lesson is not None else ()
        if (
            lesson is not None
        ):  # the detail that suits the task (a circle needs more Gaussians than BIC picks)
            c["components"].value = str(lesson.components)
        c["variant"].options = tuple(variant_words(v) for v in variants) or ("-",)
        c["variant"].visible = bool(variants)
        if self.session.variant in variants:
            c["variant"].value = variant_words(self.session.variant)
        for name in ("robot", "arm", "task", "variant"):
            c[name].on_update(g(lambda _: self.configure()))
        c["object"].on_update(g(lambda _: self.select_object(c["object"].value)))
        c["size"].on_update(g(lambda _: self.resize()))
        c["delete_object"].on_click(g(lambda _: self.delete_object()))
        for k, slider in enumerate(c["alphas"]):
            slider.on_update(g(lambda _, k=k: self.alpha_moved(k)))
        c["train"].on_click(g(lambda _: self.train()))
        chosen = next(  # the method the learner last tried (not "ds" when a practice played for it)
            (r["method"] for r in reversed(self.session.reproductions)
             if r.get("played", TAUGHT) == TAUGHT and not r.get("imitator")),
            self.session.method,
        )  # fmt: skip
        if chosen in METHOD_LABELS.values():
            c["method"].value = label_of(METHOD_LABELS, chosen)
        self.live.plan_method = METHOD_LABELS[c["method"].value]
        c["method"].on_update(
            g(lambda _: setattr(self.live, "plan_method", METHOD_LABELS[c["method"].value]))
        )
        c["try"].on_click(lambda _: self.live.command(g(self.reproduce)))
        c["export"].on_click(g(lambda _: self.export()))
        c["import"].on_upload(g(lambda _: self.import_session()))
        c["rerun"].on_click(g(lambda _: self.download_recording()))

    # --- teaching -------------------------------------------------------------------------------------------
    def recording_changed(self) -> None:
        if not self.view.watch:
            self.c["record"].disabled = self.view.recording
            self.c["stop"].disabled = not self.view.recording
        count = len(self.session.demonstrations)
        self.view.panels.status.content = (
            "**Recording**: move the hand through the task, then let go (or press Stop)."
            if self.view.recording
            else f"{plural(count, 'demonstration')}. Do 4-6 (press **New start** before each), then open "
            "**Learn** and press **Teach**."
            if count
            else self.view.panels.hint
        )

    def new_start(self) -> None:
        """Move the arm to a new start posture (seeded by the count of new starts in this view)."""
        self.starts += 1
        state = self.session.new_start(seed=self.starts)
        self.start_chosen, self.tried = True, False
        self.show_posture(state["joint_angles"])
        self.live.push_poses(force=True)

    def show_posture(self, q: list[float]) -> None:
        """Set the joint sliders to the arm's posture ``q`` [rad] (their callbacks ignore it)."""
        for slider, angle in zip(self.c.get("joints", []), q, strict=False):
            slider.value = float(np.clip(round(angle * DEG, 1), slider.min, slider.max))

    def toggle_hand(self) -> None:
        self._hand_closed = not self._hand_closed
        with self.session.lock:
            self.session.world().set_gripper(self._hand_closed)

    def show_me(self, count: int) -> None:
        """The scripted teacher records ``count`` demonstrations; the status says so."""
        showing = plural(count, "demonstration")
        self.view.panels.status.content = f"The robot's teacher is recording {showing}..."
        added = self.session.auto_demonstrate(count, seed=int(time.time()) % 1000)
        total = len(self.session.demonstrations)
        self.view.panels.status.content = (
            f"**Show me added {plural(len(added), 'demonstration')}** by the robot's teacher (now {total}): "
            "see them in the list. Open **Learn** and press **Teach**."
        )

    def joints_moved(self) -> None:
        q = np.array([s.value for s in self.c["joints"]]) / DEG
        self.live.drag_to(self.view.arm.hand_position(q))
        self.live.let_go(report=False)
        self.start_chosen, self.tried = True, False

    def configure(self) -> None:
        robot, arm = ROBOT_LABELS[self.c["robot"].value], self.c["arm"].value
        task = TASK_LABELS[self.c["task"].value]
        variants = get_lesson(task).variants if task is not None and task == self.session.task else ()
        variant = next((v for v in variants if variant_words(v) == self.c["variant"].value), "keep")
        chosen = (self.session.robot, self.session.arm, self.session.task)
        if (robot, arm, task) != chosen or variant not in ("keep", self.session.variant):
            self.session.configure(robot=robot, arm=arm, task=task, variant=variant)

    # --- scene ----------------------------------------------------------------------------------------------
    def objects_changed(self, objects: list[SceneObject]) -> None:
        if self.view.watch:
            return
        names = tuple(o.name for o in objects) or ("none",)
        current = self.c["object"].value
        self.c["object"].options = names
        self.c["object"].value = current if current in names else names[0]

    def select_object(self, name: str) -> None:
        if name not in self.session.scene:
            return
        self.c["object"].value = name
        self.c["size"].value = tuple(self.session.scene[name].size)

    def _edit(self, name: str, change: Any) -> None:
        objects = [o.to_dict() for o in self.session.scene]
        self.session.set_scene(
            [change(o) if o["name"] == name else o for o in objects if change(o) is not None]
        )

    def resize(self) -> None:
        name, size = self.c["object"].value, list(self.c["size"].value)
        if name in self.session.scene and not np.allclose(self.session.scene[name].size, size):
            self._edit(name, lambda o: {**o, "size": size} if o["name"] == name else o)

    def delete_object(self) -> None:
        name = self.c["object"].value
        if name in self.session.scene:
            self._edit(name, lambda o: None if o["name"] == name else o)

    # --- learning -------------------------------------------------------------------------------------------
    def alpha_moved(self, k: int) -> None:
        if self._normalising:
            return
        sliders = self.c["alphas"]
        values = normalised([s.value for s in sliders], k, sliders[k].value)
        self._normalising = True
        try:
            for j, slider in enumerate(sliders):
                if j != k:
                    slider.value = round(values[j], 3)
        finally:
            self._normalising = False
        if self.view.watch or self.session.model is None:
            return  # Teach uses them when it trains.
        self.session.set_alphas(values)  # The trained model re-weighted, no refit (3.29).
        if METHOD_LABELS[self.c["method"].value] in ALPHA_METHODS:  # Re-plan at once with the new weights,
            self.live.command(self.view.guarded(lambda: self.reproduce(weighted=True)))  # not the practice.

    def train(self) -> None:
        c = self.c
        frames = ["joints"] * c["use_joints"].value + ["hand"] * c["use_hand"].value
        if c["use_objects"].value:
            frames += [f"object:{o.name}" for o in self.session.scene if o.kind in ("box", "dot")]
        if not frames:
            raise InvalidInput("frames: tick at least one of posture, hand path, objects", field="frames")
        components = c["components"].value
        k = "auto" if components == COMPONENT_OPTIONS[0] else int(components)
        self.view.panels.status.content = "Learning from the demonstrations..."
        self.session.train(components=k, frames=frames, alphas=[s.value for s in c["alphas"]])

    def show_learned(self, info: dict[str, Any] | None) -> None:
        if info is None:
            return
        shares = relative_weights(info["frame_weights"])
        weights = ", ".join(f"{frame_words(f)} {w:.0%}" for f, w in shares.items())
        hint = "" if self.view.watch else " Now press **Try it**."
        self.view.panels.status.content = f"**What it learned:** {info['explanation']}{hint}"
        if not self.view.watch:
            self.c["learned"].content = (
                f"How much each view matters, from how alike the demonstrations are there (sums to 100%): "
                f"{weights}."
            )
            show_bic(self.c["bic"], info)

    def imitator(self) -> str | None:
        """The imitator robot chosen in the dropdown, None for the demonstrator (the session's robot)."""
        robot = None if self.view.watch else IMITATOR_LABELS[self.c["imitator"].value]
        return None if robot == self.session.robot else robot

    def reproduce(self, weighted: bool = False) -> None:
        """Try it with the chosen method; while a successful practice holds for this start in this scene
        (:meth:`~studio.session.session.Session.practised_from`), the practised motion plays instead,
        unless ``weighted`` (a weight slider moved: the chosen method re-plans with the new weights)."""
        imitator = self.imitator()
        method = METHOD_LABELS[self.c["method"].value] if not self.view.watch else PRACTISED_METHOD
        if (
            imitator is not None
        ):  # The imitator starts from its own compromise posture, with a chapter-3 method.
            method = method if method in IMITATOR_METHODS else IMITATOR_METHODS[0]
            self.session.reproduce(method=method, start=None, imitator=imitator)
            return
        start = self.practice_start()
        try:
            self.session.reproduce(method=self._played_method(method, start, weighted), start=start)
        except InvalidInput as error:  # The arm rests against an object: start where the demonstrations did.
            if getattr(error, "field", None) != "start" or start is None:
                raise
            words = str(error).removeprefix("start: ")
            self.view.notify(
                "Started where the demonstrations did", f"not from where the arm stands: {words}"
            )
            start = None
            self.session.reproduce(method=self._played_method(method, None, weighted), start=None)
        self.tried, self.tried_from = True, start

    def _played_method(self, method: str, start: dict[str, Any] | None, weighted: bool) -> str:
        """``method``, or the practised one while a practice holds from ``start`` (not when ``weighted``)."""
        if weighted or method == PRACTISED_METHOD or self.session.practised_from(start) == TAUGHT:
            return method
        return PRACTISED_METHOD

    def start(self) -> dict[str, Any] | None:
        """Where Try it starts: where the learner put the arm (:attr:`start_chosen`), else where the
        demonstrations started (None)."""
        if not self.start_chosen:
            return None
        with self.session.lock:
            return {"joint_angles": self.session.world().joint_positions().tolist()}

    def practice_start(self) -> dict[str, Any] | None:
        """Where Try it and Practise start: where the last Try it started, else :meth:`start` (so Try it
        after Practise starts where the practice did, and plays it)."""
        return self.tried_from if self.tried else self.start()

    def show_result(self, data: dict[str, Any]) -> None:
        text = result_words(data, self.session.robot, goal_noun(self.session.task))
        if not data.get("imitator"):
            alphas = (self.session.model_info or {}).get("alphas")
            text += " " + played_words(data.get("played"), data["method"], alphas)
        self.view.panels.expert.content = (
            f"Last reproduction: cost H = {data['H']:.3f} (3.29), method {data['method']}."
        )
        self.view.panels.status.content = text
        if not self.view.watch:
            self.c["result"].content = text
            with self.session.lock:  # the sliders show where the reproduction left the arm
                self.show_posture(self.session.world().joint_positions().tolist())

    # --- session --------------------------------------------------------------------------------------------
    def export(self) -> None:
        data = self.view.manager.export(self.session.id)
        self.view.client.send_file_download(f"rbd-session-{self.session.id}.zip", data)

    def download_recording(self) -> None:
        data = self.session.recording_snapshot()
        self.view.client.send_file_download(f"rbd-session-{self.session.id}.rrd", data)

    def import_session(self) -> None:
        upload = self.c["import"].value
        session = self.view.manager.import_archive(upload.content)
        self.view.client.add_notification(
            "Session imported", f"Open it: /viser/s/{session.id}/", auto_close_seconds=20.0, color="green"
        )
