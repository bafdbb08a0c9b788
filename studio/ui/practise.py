"""The Practise tab wired to the session's relearning jobs (chapter 4), and kept current from their events.

Practice runs a relearning job on the session; the panel shows its reward curve (the best so far rises),
its progress and, when it ends, what it did in plain words (:func:`studio.ui.wording.practice_words`).
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from studio.ui.panels import RELEARNING_LABELS
from studio.ui.view_protocol import StudioView
from studio.ui.wording import compare_sentence, curve_data, curve_title, label_of, practice_words


class Practising:
    """Callbacks of one :class:`~studio.ui.view.ClientView`'s practice controls."""

    def __init__(self, view: StudioView) -> None:  # a studio.ui.view.ClientView
        self.view, self.session, self.live = view, view.session, view.live
        self.c = view.controls
        self.job_id: str | None = None
        self.shown_job: str | None = None
        """The job whose trials are drawn."""
        self.compare: dict[str, list[float]] = {}
        self.comparing = False
        self.compared: list[str] = []

    def wire(self) -> None:
        if self.view.watch:
            return
        c, g = self.c, self.view.guarded
        c["relearn"].on_click(g(lambda _: self.relearn()))
        c["cancel"].on_click(g(lambda _: self.job_id and self.session.cancel_job(self.job_id)))
        c["compare"].on_click(g(lambda _: self.start_compare()))

    def relearn(self, method: str | None = None) -> str:
        c = self.c
        method = method or RELEARNING_LABELS[c["relearn_method"].value]
        job = self.session.start_relearning(
            method=method,
            budget=int(c["budget"].value),
            seed=int(c["seed"].value),
            start=self.view.actions.practice_start(),
            stop_on_success=False,
            stop_if_first_succeeds=True,
        )  # from where Try it started; the whole budget (the best-so-far curve shows it improving after
        # the first success) unless the plain DS already succeeds
        self.job_id = job["id"]
        return job["id"]

    def job_event(self, kind: str, data: dict[str, Any]) -> None:
        p = self.view.panels
        if kind == "job_started":
            self.job_id = data["id"]
            p.progress.visible, p.progress.value = True, 0.0
            p.curve.data = (np.zeros(1), np.zeros(1), np.zeros(1))
            p.curve.visible = True
            p.curve.scales = {"x": {"time": False, "range": (0.0, float(data["budget"]))}}
            p.curve.title = "Reward per trial"
            method = label_of(RELEARNING_LABELS, data["method"])
            p.status.content = f"Practising with {method}: watch the trials (faded) and the best (bright)."
        if not self.view.watch:
            self.c["cancel"].disabled = kind == "job_done"
            self.c["relearn"].disabled = kind != "job_done"
        job_id = data.get("job") or data.get("id") or ""
        self.shown_job = job_id or self.shown_job
        rewards = [t[1] for t in self.live.trials.get(job_id, [])]
        if rewards:
            p.curve.data = curve_data(rewards)
            p.curve.title = curve_title(rewards)
        if kind == "trial" and self.job_id is not None:
            budget = self.session.job(self.job_id)["budget"]
            p.progress.value = min(100.0, 100.0 * len(rewards) / budget)
        if kind == "job_done":
            p.progress.value = 100.0
            p.status.content = practice_words(data)
            self.compare[data["method"]] = [t["reward"] for t in data["trials"]]
            self._plot_compare()
            if self.comparing:
                self.compared.append(compare_sentence(label_of(RELEARNING_LABELS, data["method"]), data))
                p.compare_words.content = "  \n".join(self.compared)

    def show_job(self, job: dict[str, Any], words: bool = True) -> None:
        """The latest relearning job as a browser that (re)connects sees it: its reward curve and state."""
        p, running = self.view.panels, job["status"] == "running"
        rewards = [t["reward"] for t in job["trials"]]
        p.curve.scales = {"x": {"time": False, "range": (0.0, float(job["budget"]))}}
        p.curve.visible = True
        if rewards:
            p.curve.data = curve_data(rewards)
            p.curve.title = curve_title(rewards)
        if words and not running:
            p.status.content = practice_words(job)
        p.progress.visible, p.progress.value = True, min(100.0, 100.0 * len(rewards) / job["budget"])
        self.job_id = job["id"] if running else None
        self.shown_job = job["id"]
        if not self.view.watch:
            self.c["cancel"].disabled, self.c["relearn"].disabled = not running, running

    def start_compare(self) -> None:
        self.compare, self.compared = {}, []
        self.view.panels.compare_words.content = ""
        threading.Thread(target=self.view.guarded(self._compare), name="studio-compare", daemon=True).start()

    def _compare(self) -> None:
        """Run the three methods one after the other, saying which runs; end with a sentence for each."""
        methods = list(RELEARNING_LABELS.items())
        self.comparing = True
        try:
            for k, (label, method) in enumerate(methods):
                job = self.relearn(method)
                while self.session.job(job)["status"] == "running":
                    self.view.panels.status.content = (
                        f"Comparing the practice methods: **{label}** ({k + 1} of {len(methods)}), "
                        f"{len(self.session.job(job)['trials'])} trials so far..."
                    )
                    time.sleep(0.2)
        finally:
            self.comparing = False
        self.view.panels.status.content = "**Compared the practice methods.** " + " ".join(self.compared)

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
