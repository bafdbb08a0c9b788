"""The Python API (``import studio``): cheap to import, the studio's own errors, sessions on disk."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import studio
from studio.exceptions import InvalidInput, ModelError, NotFound

ROOT = Path(__file__).resolve().parents[1]


def test_import_studio_loads_nothing_heavy() -> None:
    code = "import sys, studio; print(sorted(m for m in ('numpy', 'fastapi', 'mujoco') if m in sys.modules))"
    answer = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert answer.stdout.strip() == "[]", answer.stderr
    assert {"open", "Studio", "Session", "Job", "Reproduction", "RelearningResult"} <= set(dir(studio))
    with pytest.raises(AttributeError):
        studio.nothing  # noqa: B018


def test_a_session_round_trip(tmp_path: Path) -> None:
    with studio.open(tmp_path, recording=False) as lab:
        with pytest.raises(InvalidInput, match="robot"):
            lab.create(robot="r2d2")
        session = lab.create(task="box")
        with pytest.raises(ModelError, match="train"):
            session.reproduce()
        (demo,) = session.demonstrate(1, seed=4)
        assert demo.hand_path.shape == (demo.t.size, 3) and list(session.demonstrations) == [0]
        session.train(components=2)
        result = session.reproduce("gamma-ik")
        assert isinstance(result.joint_angles, np.ndarray) and result.joint_angles.shape[0] == result.t.size
        (kept,) = session.reproductions()
        np.testing.assert_array_equal(kept.joint_angles, result.joint_angles)
        assert [s["id"] for s in lab.sessions()] == [session.id]
    with studio.open(tmp_path, recording=False) as again:  # everything was on disk
        reopened = again.session(session.id)
        assert list(reopened.demonstrations) == [0] and reopened.summary()["model"]["components"]
        with pytest.raises(NotFound):
            again.session("nope")


def test_a_job_times_out_reports_progress_and_ends_with_its_session(tmp_path: Path) -> None:
    with studio.open(tmp_path, recording=False) as lab:
        with lab.create(task="box") as session:
            session.demonstrate(2, seed=1)
            session.train(components=2)
            seen: list[tuple[int, int]] = []
            three = threading.Event()

            def progress(done: int, total: int, trial: dict) -> None:
                seen.append((done, total))
                if done >= 3:
                    three.set()

            job = session.relearn("cmaes", budget=2000, seed=1, stop_on_success=False, progress=progress)
            with pytest.raises(TimeoutError, match="still running"):
                job.wait(timeout=0.2)
            assert three.wait(120) and not job.done
            assert seen[:3] == [(1, 2000), (2, 2000), (3, 2000)]
        # leaving the session's block cancelled the job and kept its trials
        result = job.wait(timeout=120)
        assert result.status == "cancelled" and 1 <= result.rewards.size < 2000
        assert result.rewards.dtype == float and result.successes.shape == result.rewards.shape


def test_the_previous_jobs_late_end_does_not_end_the_next_job() -> None:
    """The headless example's second relearning returned at once with no trials (seen in a fresh clone): the
    first job's ``job_done`` came after its state read as ended, while the next job's id was still unknown."""
    from studio.client.job import Job
    from studio.session.events import Event

    class Announcer:  # the two calls Job makes on a session
        def __init__(self) -> None:
            self.subscribers: list = []

        def subscribe(self, callback):  # noqa: ANN001, ANN202
            self.subscribers.append(callback)
            return lambda: self.subscribers.remove(callback)

        def job(self, job_id: str) -> dict:
            return {"id": job_id, "status": "running", "trials": []}

    session = Announcer()

    def start() -> dict:
        for callback in list(session.subscribers):  # the first job's end, announced late
            callback(Event("job_done", "s", {"id": "first"}))
        return {"id": "second", "method": "taguchi", "status": "running"}

    job = Job(session, start, budget=10, progress=None)  # type: ignore[arg-type]
    assert not job.done and session.subscribers  # still listening for its own end
    session.subscribers[0](Event("job_done", "s", {"id": "second"}))
    assert job._done.is_set() and not session.subscribers
