"""Training: the task model of chapter 3 (a GMM per frame, 3.18-3.29) and the DS model of
chapters 4-5.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from studio.arm.ds_model import fit_ds_model
from studio.exceptions import ModelError
from studio.learn.cost import frame_alphas
from studio.learn.reproduce import TaskModel, fit_task_model
from studio.session.checks import check_alphas, check_components
from studio.session.data import (
    default_frames,
    model_arrays,
    model_summary,
    task_goal,
)
from studio.session.files import (
    save_models,
)
from studio.session.state import SessionState
from studio.session.teaching import owners_of, training_keys, training_set


def reweighted(model: TaskModel, alphas: Sequence[float]) -> TaskModel:
    """``model`` with the frame weights alpha_1..3 (3.29) shared as :func:`fit_task_model` shares them
    (alpha_3 split equally among the object frames); the GMMs are the same objects, not refitted."""
    a1, a2, a3 = (float(a) for a in alphas)
    objects = [f for f in model.frames if f.startswith("object:")]
    alpha = {"joints": a1, "hand": a2, **{f: a3 / len(objects) for f in objects}}
    if not objects:
        alpha["object"] = a3  # No object frame: alpha_3 is missing and the others are rescaled.
    weights = frame_alphas(alpha, {f: True for f in model.frames})
    return replace(model, alphas={f: a for f, a in weights.items() if f in model.frames})


def bic_curve(model: TaskModel) -> dict[str, dict[str, Any]]:
    """Per frame: each K tried, its BIC with the effective sample count (3.21, :mod:`studio.learn.selection`)
    and the K chosen, the lowest; where K was given, that K alone with its plain BIC."""
    curves = {}
    for frame, gmm in model.gmms.items():
        ks = sorted(gmm.bic_)
        curves[frame] = {"k": ks, "bic": [float(gmm.bic_[k]) for k in ks], "chosen": int(gmm.n_components_)}
    return curves


class LearningCommands(SessionState):
    """The session's learning commands."""

    def train(
        self,
        components: int | str = "auto",
        frames: Sequence[str] | None = None,
        alphas: Sequence[float] = (1 / 3, 1 / 3, 1 / 3),
        seed: int = 0,
    ) -> dict[str, Any]:
        """Encode the demonstrations per frame with GMMs (3.18-3.21) and weight the frames (3.27-3.29).

        ``frames`` defaults to "joints", "hand" and "object:<name>" for each box or dot every demonstration
        saw; ``components`` is K in 1..10 or "auto" (BIC); ``alphas`` are alpha_1..3 of (3.29).
        """
        with self._lock:
            if not self.demonstrations:
                raise ModelError("train: record at least one demonstration first")
            check_components(components)
            weights = check_alphas(alphas)
            mode, keys = training_keys(owners_of(self.demonstrations), self.checks, self.robot, self.arm)
            if not keys:
                raise ModelError(
                    f"train: no demonstration of the {self.arm} arm to learn from (those that missed the "
                    'goal are left out: keep one with PATCH .../demonstrations/{k} {"keep": true})'
                )
            demos = training_set(self.demonstrations, keys, self.robot, self.arm)
            frames = default_frames(demos, self.scene) if frames is None else frames
            model = fit_task_model(demos, frames, components, weights, seed)
            # The dynamical systems of chapters 4-5 reach the box: their speed profiles and goal frame are
            # fitted on the same demonstrations, once here rather than at every reproduction or trial.
            ds_model = fit_ds_model(demos, seed=seed) if all("box" in d.objects for d in demos) else None
            info = {
                **model_summary(model, keys, seed),
                "bic_curve": bic_curve(model),
                "requested_components": components,
                "teaching": mode,
            }
            save_models(self.store, self.id, model, ds_model)
            self.model, self.ds_model, self.model_info = model, ds_model, info
            self.practice = None  # a practice improves the training it started from
            self._save()
            self._emit("model_trained", info, model_arrays(model, self.scene))
            return info

    def set_alphas(self, alphas: Sequence[float]) -> dict[str, Any]:
        """Re-weight the trained model's frames by alpha_1..3 (3.29) without refitting a GMM: the methods
        :data:`~studio.session.teaching_summary.ALPHA_METHODS` reproduce with the new weights at once."""
        with self._lock:
            if self.model is None or self.model_info is None:
                raise ModelError("alphas: train a model first (Teach in the studio, POST .../model)")
            model = reweighted(self.model, check_alphas(alphas))
            info = {**self.model_info, "alphas": {f: float(a) for f, a in model.alphas.items()}}
            save_models(self.store, self.id, model, self.ds_model)
            self.model, self.model_info = model, info
            self._save()
            self._emit("model_reweighted", {"alphas": info["alphas"]})
            return info

    def goal(self) -> np.ndarray:
        """Where the hand must end: over the box (4.6) for the box task, else the learned hand path's end."""
        return task_goal(self.task, self.scene, self.model)
