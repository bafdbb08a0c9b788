"""A learner's session: robot, arm, task, scene, demonstrations, trained model, reproductions and relearning.

:class:`Session` gathers the command groups (setup, demonstrating, learning, reproducing, relearning, one
module each) on the shared state of :class:`~studio.session.state.SessionState`, whose docstring says how
commands are saved and serialised.
"""

from __future__ import annotations

from studio.exceptions import NotFound
from studio.session.demonstrating import DemonstrationCommands
from studio.session.learning import LearningCommands
from studio.session.relearning import RelearningCommands
from studio.session.reproducing import ReproductionCommands
from studio.session.setup import SetupCommands
from studio.session.state import IMITATOR_METHODS, REPRODUCTION_METHODS, TASKS

__all__ = ["IMITATOR_METHODS", "REPRODUCTION_METHODS", "TASKS", "Session"]


class Session(
    SetupCommands, DemonstrationCommands, LearningCommands, ReproductionCommands, RelearningCommands
):
    """One learner's world. Build it with :class:`~studio.session.manager.SessionManager`; every public method
    is a command.

    Commands return JSON-safe dicts (what the API answers) and raise :class:`~studio.exceptions.InvalidInput`
    (bad value), :class:`~studio.exceptions.Conflict` (a command that conflicts with the state),
    :class:`~studio.exceptions.NotFound` or :class:`~studio.exceptions.ModelError` (train first).
    """

    def announce(self) -> None:
        """Emit the session's robot, arm, task and scene, as a newly created session does (its Rerun
        recording starts with them)."""
        self._emit("session_configured", {"robot": self.robot, "arm": self.arm, "task": self.task})
        self._emit("scene_changed", self.scene_view())

    def recording_snapshot(self) -> bytes:
        """A complete .rrd of the session's recording so far (:class:`NotFound` when recording is off)."""
        data = self.recorder.snapshot()
        if data is None:
            raise NotFound(f"session {self.id} has no Rerun recording (recording is off)")
        return data

    def close(self) -> None:
        """Stop running jobs (they end as ``interrupted``) and close the recording."""
        self.jobs.interrupt()
        self.recorder.close()
