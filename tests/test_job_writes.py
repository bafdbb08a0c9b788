"""A relearning job writes its trials in groups, at most every WRITE_INTERVAL, and all of them before it reads
as ended: what is on disk at the end equals what it reports (#15: two fsynced writes a trial cost more than
the trial)."""

import threading
import time

import numpy as np

from studio.learn.improve.policy import toy_reaching_problem
from studio.session.job import WRITE_INTERVAL, RelearningJob


def test_a_job_writes_its_trials_in_groups_and_all_of_them_before_it_ends() -> None:
    appended, saved, seen_at_end = [], [], []

    def emit(kind: str, data: dict, arrays: dict) -> None:
        if kind == "job_done":
            seen_at_end.append((sum(len(group) for group in appended), saved[-1]["status"]))

    job = RelearningJob(
        "j1", "cmaes", 200, 0, toy_reaching_problem, saved.append, appended.append, emit,
        lambda trajectory: np.zeros((2, 3)), {"stop_on_success": False},
    )  # fmt: skip
    begin = time.monotonic()
    job.start()
    job._thread.join(60)
    elapsed = time.monotonic() - begin
    state = job.snapshot()
    trials = [t for group in appended for t in group]
    assert state["status"] == "done" and len(state["trials"]) == 200
    assert trials == state["trials"]  # every trial on disk, once, in order
    assert len(appended) <= 2 + elapsed / WRITE_INTERVAL < 200  # in groups, not one write a trial
    assert seen_at_end == [(200, "done")]  # on disk, and the state saved as ended, before job_done
    assert saved[-1]["best_reward"] == state["best_reward"] and "trials" not in saved[-1]


def _job(save, append, emit=lambda kind, data, arrays: None, budget: int = 200) -> RelearningJob:
    return RelearningJob(
        "j2", "cmaes", budget, 0, toy_reaching_problem, save, append, emit,
        lambda trajectory: np.zeros((2, 3)), {"stop_on_success": False},
    )  # fmt: skip


def test_the_writes_during_a_run_are_made_beside_the_worker() -> None:
    """The periodic writes (and their fsyncs) run in a thread of their own, not in the run's (#15)."""
    threads = []

    def slow_append(trials: list) -> None:
        threads.append(threading.current_thread().name)
        time.sleep(0.05)

    job = _job(lambda state: None, slow_append, budget=400)
    job.start()
    job._thread.join(60)
    assert job.snapshot()["status"] == "done" and len(threads) >= 2
    assert all(name != job._thread.name for name in threads[:-1])  # the last, at the end, is the worker's


def test_a_failed_write_beside_the_run_fails_the_job() -> None:
    saves = []

    def save(state: dict) -> None:
        saves.append(state["status"])
        if len(saves) == 2:
            raise OSError("disk full")

    job = _job(save, lambda trials: None, budget=400)
    job.start()
    job._thread.join(60)
    state = job.snapshot()
    assert state["status"] == "failed" and "disk full" in state["error"]
