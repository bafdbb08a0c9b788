"""The studio from Python: a sessions folder, its sessions, and the commands a learner gives in the browser.

>>> import studio
>>> with studio.open("sessions") as lab, lab.create(task="box") as session:   # doctest: +SKIP
...     session.demonstrate(5, seed=1)
...     session.train(alphas=(0.2, 0.3, 0.5))
...     session.reproduce("ds").success
...     session.relearn("taguchi", budget=200, seed=1).wait().rewards

A thin layer over :class:`~studio.session.manager.SessionManager` and
:class:`~studio.session.session.Session`: the same validation, the same files on disk (every change is
there before a call returns), the same events, so a session made here opens in the browser and over HTTP.
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from studio.client.job import Job, Progress
from studio.client.results import Reproduction
from studio.demos.demonstration import Demonstration
from studio.session.manager import SessionManager, default_root
from studio.session.session import Session as _Session


class Session:
    """One session: robot, arm, task, scene, demonstrations, model, reproductions and relearning jobs.

    Use it as a context manager: leaving the block cancels a job still running (its best trial is kept)
    and writes the Rerun recording so far to disk. Errors are those of the studio
    (:class:`~studio.exceptions.InvalidInput` naming the field and its range, :class:`~studio.exceptions.
    Conflict`, :class:`~studio.exceptions.ModelError` when a model is needed first).
    """

    def __init__(self, session: _Session, manager: SessionManager) -> None:
        self._session, self._manager = session, manager

    id = property(lambda self: self._session.id, doc="The session's id (its folder in the sessions folder).")
    robot = property(lambda self: self._session.robot, doc='"hoap3", "hoap2" or "robota2".')
    arm = property(lambda self: self._session.arm, doc='"left" or "right".')
    task = property(lambda self: self._session.task, doc="The task's name, or None for a free session.")

    def summary(self) -> dict[str, Any]:
        """Robot, arm, task, scene, demonstration ids, model summary and jobs (``GET /api/sessions/{id}``)."""
        return self._session.summary()

    @property
    def scene(self) -> list[dict[str, Any]]:
        """The objects on the table: ``{"name", "kind", "position", "size"}`` each, SI units."""
        return self._session.scene_view()["objects"]

    def set_scene(self, objects: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        """Replace the objects on the table (e.g. add an obstacle); returns them as placed."""
        return self._session.set_scene(objects)["objects"]

    def configure(self, robot: str | None = None, arm: str | None = None, task: str | None = "keep") -> None:
        """Change the robot, the arm or the task (``None``: a free session; ``"keep"``: leave it)."""
        self._session.configure(robot, arm, task)

    # --- demonstrations -------------------------------------------------------------------------------------
    def demonstrate(self, count: int = 4, seed: int = 1) -> list[Demonstration]:
        """Let the task's scripted teacher record ``count`` demonstrations (seeded); returns them."""
        views = self._session.auto_demonstrate(count, seed)
        return [self._session.demonstrations[view["index"]] for view in views]

    def add_demonstration(self, demonstration: Demonstration | Mapping[str, Any]) -> int:
        """Add a demonstration (a :class:`Demonstration` of this arm, or the HTTP upload's fields:
        ``t``, ``joint_angles`` and optionally ``gripper``); returns its index."""
        if isinstance(demonstration, Demonstration):
            demonstration = {
                "t": demonstration.t.tolist(),
                "joint_angles": demonstration.joint_angles.tolist(),
                "gripper": demonstration.gripper.tolist(),
            }
        return int(self._session.upload_demonstration(demonstration)["index"])

    @property
    def demonstrations(self) -> dict[int, Demonstration]:
        """Every demonstration by index (arrays: ``t``, ``joint_angles``, ``hand_path``, ``objects``...)."""
        with self._session.lock:
            return dict(sorted(self._session.demonstrations.items()))

    def delete_demonstration(self, index: int) -> None:
        """Remove demonstration ``index`` (the model stays until the next :meth:`train`)."""
        self._session.delete_demonstration(index)

    # --- learning and reproducing ---------------------------------------------------------------------------
    def train(
        self,
        components: int | str = "auto",
        alphas: Sequence[float] = (1 / 3, 1 / 3, 1 / 3),
        frames: Sequence[str] | None = None,
        seed: int = 0,
    ) -> dict[str, Any]:
        """Encode the demonstrations with one GMM per frame (3.18-3.21; ``components`` K or "auto" by BIC)
        and weight the frames by ``alphas`` (3.29); returns K, the frame weights and a sentence."""
        return self._session.train(components, frames, alphas, seed)

    def reproduce(
        self,
        method: str = "gamma-ik",
        start: Sequence[float] | np.ndarray | None = None,
        imitator: str | None = None,
    ) -> Reproduction:
        """Reproduce the task in the current scene and play it on the simulated arm.

        ``start``: the arm's joint angles [rad] to start from (default: the learned start); ``imitator``:
        another robot reproducing the retargeted task (3.4.1).
        """
        where = None if start is None else {"joint_angles": np.asarray(start, float).tolist()}
        return Reproduction.from_record(self._session.reproduce(method, where, imitator))

    def reproductions(self) -> list[Reproduction]:
        """The reproductions kept (the last 50), oldest first, read back from disk."""
        kept = self._session.list_reproductions()
        return [Reproduction.from_record(self._session.reproduction(view["id"])) for view in kept]

    def relearn(
        self,
        method: str = "taguchi",
        budget: int = 30,
        seed: int = 0,
        *,
        progress: Progress | None = None,
        start: Sequence[float] | np.ndarray | None = None,
        stop_on_success: bool = True,
        reward_threshold: float | None = None,
    ) -> Job:
        """Start relearning by trial and error ("nac" 4.5, "taguchi" 4.7, "cmaes") at most ``budget`` trials;
        returns the running :class:`Job` (``job.wait()`` gives the result). ``progress(done, total,
        trial)`` is called after each trial, from the worker thread."""
        where = None if start is None else {"joint_angles": np.asarray(start, float).tolist()}

        def begin() -> dict[str, Any]:
            options = {"stop_on_success": stop_on_success, "reward_threshold": reward_threshold}
            return self._session.start_relearning(method, budget, seed, where, **options)

        return Job(self._session, begin, budget, progress)

    # --- files ----------------------------------------------------------------------------------------------
    def export(self, path: str | os.PathLike[str]) -> Path:
        """Write the session as one archive file (what ``GET .../export`` downloads; the studio's
        :meth:`Studio.import_archive` and ``POST /api/sessions/import`` read it); returns the path."""
        path = Path(path)
        path.write_bytes(self._manager.export(self.id))
        return path

    def save_recording(self, path: str | os.PathLike[str]) -> Path:
        """Write the session's Rerun recording so far to ``path`` (a complete ``.rrd``); returns the path."""
        path = Path(path)
        path.write_bytes(self._session.recording_snapshot())
        return path

    def close(self) -> None:
        """Cancel a running job (its best trial is kept) and write the recording so far to disk; the
        session stays usable."""
        for job in self._session.list_jobs():
            if job["status"] == "running":
                self._session.cancel_job(job["id"])
        self._session.recorder.flush()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<studio.Session {self.id} {self.robot} {self.arm} arm, task {self.task}>"


class Studio:
    """The sessions of a folder (``./sessions`` or ``$STUDIO_SESSIONS`` by default), opened at once.

    Close it (or use it as a context manager) to end running jobs and close the Rerun recordings: until
    then a recording's last events may not be on disk. Python closes it at exit if you do not.

    Parameters
    ----------
    folder : path, optional
        The sessions folder; created when missing. The server (``studio serve --sessions``) uses the same.
    recording : bool, default True
        Keep a Rerun recording per session.
    """

    def __init__(self, folder: str | os.PathLike[str] | None = None, *, recording: bool = True) -> None:
        self.folder = Path(default_root() if folder is None else folder)
        self._manager = SessionManager(self.folder, recording)
        # Closed at the latest when the studio is collected or Python exits (a notebook that never calls
        # close() still gets its recordings written).
        self._close = weakref.finalize(self, self._manager.close)

    def create(self, robot: str = "hoap3", arm: str = "right", task: str | None = "box") -> Session:
        """A new session with the task's table and objects (tasks: box, chess, sugar, bucket, stirring,
        dots; None for a free one)."""
        return Session(self._manager.create(robot, arm, task), self._manager)

    def session(self, session_id: str) -> Session:
        """The session ``session_id`` (:class:`~studio.exceptions.NotFound` if there is none)."""
        return Session(self._manager.get(session_id), self._manager)

    def sessions(self) -> list[dict[str, Any]]:
        """Summaries of every session, oldest first."""
        return self._manager.list()

    def delete(self, session_id: str) -> None:
        """Stop the session's jobs and remove it from disk."""
        self._manager.delete(session_id)

    def import_archive(self, path: str | os.PathLike[str]) -> Session:
        """Add the session stored in an exported archive, as a new session."""
        return Session(self._manager.import_archive(Path(path).read_bytes()), self._manager)

    def close(self) -> None:
        """Stop running jobs (they end ``interrupted``) and close every recording (idempotent)."""
        self._close()

    def __enter__(self) -> Studio:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<studio.Studio {self.folder} ({len(self._manager.list())} sessions)>"


def open(folder: str | os.PathLike[str] | None = None, *, recording: bool = True) -> Studio:
    """Open the studio on a sessions folder: ``with studio.open("sessions") as lab: ...``."""
    return Studio(folder, recording=recording)
