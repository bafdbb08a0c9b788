"""The panel's controls wired to the session's commands, and the panel kept current from its events.

Every callback goes through :meth:`ClientView.guarded` (errors become notifications). Commands that touch
the simulation run on the live worker (in order with the drag); the others run on viser's thread pool.
"""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.scene import SceneObject
from studio.session import IMITATOR_METHODS
from studio.ui.panels import (
    COMPONENT_OPTIONS,
    DEG,
    IMITATOR_LABELS,
    METHOD_LABELS,
    RELEARNING_LABELS,
    ROBOT_LABELS,
    TASK_LABELS,
    frame_words,
    normalised,
    plural,
    relative_weights,
)

if TYPE_CHECKING:
    from studio.ui.view import ClientView


def _label_of(mapping: dict[str, Any], value: Any) -> str:
    return next(label for label, v in mapping.items() if v == value)


OUT_OF_REACH = "The box is out of the arm's reach: move it closer to the robot."


def curve_data(rewards: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Trial numbers, rewards and the best reward so far (the curve that rises as it learns)."""
    r = np.asarray(rewards, float)
    return np.arange(r.size, dtype=float), r, np.maximum.accumulate(r)


def curve_title(rewards: list[float]) -> str:
    """The reward curve's title with its last and best values (the numbers without hovering)."""
    return f"Reward per trial (last {rewards[-1]:.1f}, best {max(rewards):.1f})"


def plain_error(error: str | None) -> str:
    """A failed job's error as a sentence that says what to do."""
    text = str(error or "")
    if "out of reach" in text:
        return OUT_OF_REACH
    if "touches" in text or "enclose" in text:
        detail = text.split(": ", 1)[-1]
        return f"The arm cannot start from here ({detail}): press **New start** or move the obstacle."
    return f"Practice stopped with an error: {text or 'unknown'}."


class Actions:
    """Callbacks of one :class:`~studio.ui.view.ClientView`'s controls."""

    def __init__(self, view: ClientView) -> None:
        self.view, self.session, self.live = view, view.session, view.live
        self.c = view.controls
        self._normalising = False
        self._hand_closed = False
        self.job_id: str | None = None
        self.starts = 0
        self.compare: dict[str, list[float]] = {}

    def wire(self) -> None:
        if self.view.watch:
            return
        c, g = self.c, self.view.guarded
        c["record"].on_click(lambda _: self.live.command(g(self.session.start_recording)))
        c["stop"].on_click(lambda _: self.live.command(g(self.session.stop_recording)))
        c["new_start"].on_click(lambda _: self.live.command(g(self.new_start)))
        c["auto_record"].value = self.live.auto_record
        c["auto_record"].on_update(lambda _: setattr(self.live, "auto_record", c["auto_record"].value))
        c["auto"].on_click(g(lambda _: self.session.auto_demonstrate(4, seed=int(time.time()) % 1000)))
        c["hand"].on_click(lambda _: self.live.command(g(self.toggle_hand)))
        c["delete_demo"].on_click(g(lambda _: self.session.delete_demonstration(self._demo_index())))
        for slider in c["joints"]:
            slider.on_update(g(lambda event: event.client is not None and self.joints_moved()))
        c["robot"].value = _label_of(ROBOT_LABELS, self.session.robot)
        c["arm"].value = self.session.arm
        c["task"].value = _label_of(TASK_LABELS, self.session.task)
        for name in ("robot", "arm", "task"):
            c[name].on_update(g(lambda _: self.configure()))
        c["object"].on_update(g(lambda _: self.select_object(c["object"].value)))
        c["size"].on_update(g(lambda _: self.resize()))
        c["delete_object"].on_click(g(lambda _: self.delete_object()))
        for k, slider in enumerate(c["alphas"]):
            slider.on_update(g(lambda _, k=k: self.alpha_moved(k)))
        c["train"].on_click(g(lambda _: self.train()))
        c["try"].on_click(lambda _: self.live.command(g(self.reproduce)))
        c["relearn"].on_click(g(lambda _: self.relearn()))
        c["cancel"].on_click(g(lambda _: self.job_id and self.session.cancel_job(self.job_id)))
        c["compare"].on_click(g(lambda _: self.start_compare()))
        c["export"].on_click(g(lambda _: self.export()))
        c["import"].on_upload(g(lambda _: self.import_session()))
        c["rerun"].on_click(g(lambda _: self.download_recording()))

    def rebuild(self) -> None:
        """The robot or arm changed: draw everything again for the new one."""
        client, session, live, watch = self.view.client, self.session, self.live, self.view.watch
        manager = self.view.manager
        self.view.close()
        client.scene.reset()
        client.gui.reset()
        from studio.ui.view import ClientView

        live.attach(ClientView(client, session, live, watch, manager))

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

    def _demo_index(self) -> int:
        value = self.c["demo"].value
        if not value.startswith("#"):
            raise InvalidInput("demonstration: record one first", field="demonstration")
        return int(value[1:].split()[0])

    def demonstrations_changed(self) -> None:
        if self.view.watch:
            return
        with self.session.lock:
            demos = sorted(self.session.demonstrations.items())
        options = tuple(f"#{k} ({d.duration:.1f} s, {d.meta.get('source', '?')})" for k, d in demos) or (
            "none",
        )
        self.c["demo"].options = options
        self.c["demo"].value = options[-1]

    def joints_moved(self) -> None:
        q = np.array([s.value for s in self.c["joints"]]) / DEG
        self.live.drag_to(self.view.arm.hand_position(q))
        self.live.let_go()

    def configure(self) -> None:
        robot, arm = ROBOT_LABELS[self.c["robot"].value], self.c["arm"].value
        task = TASK_LABELS[self.c["task"].value]
        if (robot, arm, task) != (self.session.robot, self.session.arm, self.session.task):
            self.session.configure(robot=robot, arm=arm, task=task)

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
        text = (
            f"**What it learned:** {info['explanation']}\n\nHow much each view matters (relative "
            f"importance, sums to 100%): {weights}."
        )
        self.view.panels.status.content = text + " Now press **Try it**."
        if not self.view.watch:
            self.c["learned"].content = text

    def imitator(self) -> str | None:
        """The imitator robot chosen in the dropdown, None for the demonstrator (the session's robot)."""
        robot = None if self.view.watch else IMITATOR_LABELS[self.c["imitator"].value]
        return None if robot == self.session.robot else robot

    def reproduce(self) -> None:
        imitator = self.imitator()
        method = METHOD_LABELS[self.c["method"].value] if not self.view.watch else "ds"
        if (
            imitator is not None
        ):  # The imitator starts from its own compromise posture, with a chapter-3 method.
            method = method if method in IMITATOR_METHODS else IMITATOR_METHODS[0]
            self.session.reproduce(method=method, start=None, imitator=imitator)
            return
        with self.session.lock:
            start = {"joint_angles": self.session.world().joint_positions().tolist()}
        try:
            self.session.reproduce(method=method, start=start)
        except InvalidInput as error:  # The arm rests against an object: start where the demonstrations did.
            if getattr(error, "field", None) != "start":
                raise
            self.session.reproduce(method=method, start=None)

    def show_result(self, data: dict[str, Any]) -> None:
        if data.get("out_of_reach"):
            verdict = OUT_OF_REACH
        elif data["success"]:
            verdict = "It worked."
        else:
            verdict = f"It missed the box by {100 * data['reached_distance']:.1f} cm."
        hit = f" It touched the {', the '.join(data['collided_with'])}." if data.get("collided_with") else ""
        text = f"**{verdict}**{hit}"
        self.view.panels.expert.content = (
            f"Last reproduction: cost H = {data['H']:.3f} (3.29), method {data['method']}."
        )
        if data.get("imitator"):
            who = _label_of(IMITATOR_LABELS, data["imitator"])
            costs = ", ".join(f"{frame_words(f)} {h:.2f}" for f, h in data["H_per_frame"].items())
            text = (
                f"**{who} imitated the teacher** ({_label_of(IMITATOR_LABELS, self.session.robot)}); its "
                f"hand path is drawn. {text} How far it is from each view (0 = as taught): {costs}."
            )
        if not data["success"] and not data.get("out_of_reach"):
            text += " Press **Let it practise** (Practise tab)."
        self.view.panels.status.content = text
        if not self.view.watch:
            self.c["result"].content = text

    # --- relearning -----------------------------------------------------------------------------------------
    def relearn(self, method: str | None = None) -> str:
        c = self.c
        method = method or RELEARNING_LABELS[c["relearn_method"].value]
        job = self.session.start_relearning(
            method=method, budget=int(c["budget"].value), seed=int(c["seed"].value), stop_on_success=False
        )  # the whole budget: the best-so-far curve shows it improving after the first success
        self.job_id = job["id"]
        return job["id"]

    def job_event(self, kind: str, data: dict[str, Any]) -> None:
        p = self.view.panels
        if kind == "job_started":
            self.job_id = data["id"]
            p.progress.visible, p.progress.value = True, 0.0
            p.curve.data = (np.zeros(1), np.zeros(1), np.zeros(1))
            p.curve.scales = {"x": {"time": False, "range": (0.0, float(data["budget"]))}}
            p.curve.title = "Reward per trial"
            method = _label_of(RELEARNING_LABELS, data["method"])
            p.status.content = f"Practising with {method}: watch the trials (faded) and the best (bright)."
        if not self.view.watch:
            self.c["cancel"].disabled = kind == "job_done"
            self.c["relearn"].disabled = kind != "job_done"
        job_id = data.get("job") or data.get("id") or ""
        trials = self.live.trials.get(job_id, [])
        if trials:
            p.curve.data = curve_data([t[1] for t in trials])
            p.curve.title = (
                f"Reward per trial (last {trials[-1][1]:.1f}, best {max(t[1] for t in trials):.1f})"
            )
        if kind == "trial" and self.job_id is not None:
            budget = self.session.job(self.job_id)["budget"]
            p.progress.value = min(100.0, 100.0 * len(trials) / budget)
        if kind == "job_done":
            p.progress.value = 100.0
            p.status.content = self.practice_words(data)
            self.compare[data["method"]] = [t["reward"] for t in data["trials"]]
            self._plot_compare()

    def practice_words(self, job: dict[str, Any]) -> str:
        """What a finished practice did, in plain words."""
        if job["status"] == "failed":
            return f"**{plain_error(job.get('error'))}**"
        count = plural(len(job["trials"]), "trial")
        first = next((t["index"] for t in job["trials"] if t["success"]), None)
        if job["status"] == "cancelled":
            head = f"Practice cancelled after {count}."
        elif job["status"] == "interrupted":
            head = f"Practice interrupted after {count}."
        else:
            head = f"Practice done: {count}."
        if first is not None:
            return f"{head} **It succeeded** first at trial {first + 1}; the robot now plays its best trial."
        if job["best_trial"] is not None:
            return f"{head} It did not succeed yet; the robot plays its best try. Try more trials."
        return f"{head} It did not succeed yet."

    def show_job(self, job: dict[str, Any], words: bool = True) -> None:
        """The latest relearning job as a browser that (re)connects sees it: its reward curve and state."""
        p, running = self.view.panels, job["status"] == "running"
        rewards = [t["reward"] for t in job["trials"]]
        p.curve.scales = {"x": {"time": False, "range": (0.0, float(job["budget"]))}}
        if rewards:
            p.curve.data = curve_data(rewards)
            p.curve.title = curve_title(rewards)
        if words and not running:
            p.status.content = self.practice_words(job)
        p.progress.visible, p.progress.value = True, min(100.0, 100.0 * len(rewards) / job["budget"])
        self.job_id = job["id"] if running else None
        if not self.view.watch:
            self.c["cancel"].disabled, self.c["relearn"].disabled = not running, running

    def start_compare(self) -> None:
        self.compare = {}
        threading.Thread(target=self.view.guarded(self._compare), name="studio-compare", daemon=True).start()

    def _compare(self) -> None:
        for method in RELEARNING_LABELS.values():
            job = self.relearn(method)
            while self.session.job(job)["status"] == "running":
                time.sleep(0.05)

    def _plot_compare(self) -> None:
        if not self.compare:
            return
        curve = self.view.panels.compare_curve
        n = max(len(v) for v in self.compare.values())
        rows = []
        for method in RELEARNING_LABELS.values():
            rewards = np.array(self.compare.get(method, []), float)
            best = np.maximum.accumulate(rewards) if rewards.size else rewards
            rows.append(np.concatenate([best, np.full(n - best.size, best[-1] if best.size else np.nan)]))
        curve.data = (np.arange(n, dtype=float), *rows)
        curve.visible = len(self.compare) > 1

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
