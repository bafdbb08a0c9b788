"""A relearning job writes its trials in groups, at most every WRITE_INTERVAL, and all of them before it reads
as ended: what is on disk at the end equals what it reports (#15: two fsynced writes a trial cost more than
the trial)."""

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
