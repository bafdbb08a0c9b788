"""Training: the task model of chapter 3 (a GMM per frame, 3.18-3.29) and the DS model of
chapters 4-5.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from studio.arm.ds_model import fit_ds_model
from studio.exceptions import ModelError
from studio.learn.reproduce import fit_task_model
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
            demos = [self.demonstrations[k] for k in sorted(self.demonstrations)]
            frames = default_frames(demos, self.scene) if frames is None else frames
            model = fit_task_model(demos, frames, components, weights, seed)
            # The dynamical systems of chapters 4-5 reach the box: their speed profiles and goal frame are
            # fitted on the same demonstrations, once here rather than at every reproduction or trial.
            ds_model = fit_ds_model(demos, seed=seed) if all("box" in d.objects for d in demos) else None
            info = {
                **model_summary(model, sorted(self.demonstrations), seed),
                "requested_components": components,
            }
            save_models(self.store, self.id, model, ds_model)
            self.model, self.ds_model, self.model_info = model, ds_model, info
            self._save()
            self._emit("model_trained", info, model_arrays(model, self.scene))
            return info

    def goal(self) -> np.ndarray:
        """Where the hand must end: over the box (4.6) for the box task, else the learned hand path's end."""
        return task_goal(self.task, self.scene, self.model)
