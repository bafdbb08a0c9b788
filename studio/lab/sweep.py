"""Run a sweep of independent jobs: serially, in a local process pool, or on a Dask distributed cluster.

A :class:`Job` is a picklable callable, its keyword arguments and its own seed; it is called as
``fn(**kwargs, seed=seed)``. The seed travels with the job and comes back in its :class:`JobResult`, so the
same seeds give the same results whichever runner computes them, and a run can be repeated job by job.

Progress goes through one callback, ``on_progress(done, total, info)`` (../DESIGN.md); :class:`ProgressBar` is
the plain-text bar the command line puts on stderr.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from studio.exceptions import InvalidInput

ProgressCallback = Callable[[int, int, str], None]


@dataclass(frozen=True)
class Job:
    """One unit of a sweep.

    Attributes
    ----------
    fn : module-level callable (picklable), called as ``fn(**kwargs, seed=seed)``
    kwargs : its keyword arguments (picklable values)
    seed : the job's own seed, recorded in its result
    name : a label for the progress bar and the tables
    """

    fn: Callable[..., Any]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    seed: int = 0
    name: str = ""


@dataclass(frozen=True)
class JobResult:
    """What a job returned, with the seed and arguments that reproduce it and its wall time [s]."""

    name: str
    seed: int
    kwargs: Mapping[str, Any]
    value: Any
    wall_s: float


def spawn_seeds(seed: int, count: int) -> list[int]:
    """``count`` independent 32-bit seeds derived from ``seed`` (``SeedSequence(seed).spawn``), stable."""
    if count < 0:
        raise InvalidInput(f"count must be >= 0, got {count}", field="count")
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(count)]


def default_workers() -> int:
    """min(2, number of CPUs): the lab's default pool size."""
    return min(2, os.cpu_count() or 1)


class ProgressBar:
    """A plain-text progress bar, ``on_progress(done, total, info)``, redrawn in place on a text stream.

    Parameters
    ----------
    label : str
        Printed before the bar.
    stream : text stream, default ``sys.stderr``
    width : int
        Number of characters of the bar itself.
    """

    def __init__(self, label: str = "", stream: TextIO | None = None, width: int = 30) -> None:
        self.label = label
        self.stream = stream
        self.width = width
        self._start = time.perf_counter()

    def __call__(self, done: int, total: int, info: str) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.perf_counter() - self._start
        end = "\n" if done >= total else ""
        stream.write(f"\r{self.label} [{bar}] {done}/{total} {elapsed:6.1f} s {info[:40]:<40}{end}")
        stream.flush()


def _one_thread() -> None:
    """Pool initializer: one BLAS/OpenMP thread and one collision-sweep thread per worker, so ``workers``
    processes use ``workers`` cores."""
    from threadpoolctl import threadpool_limits

    from studio.sim import compiled_sweep

    threadpool_limits(1)
    compiled_sweep.THREADS = 1


def _call(job: Job) -> tuple[Any, float]:
    start = time.perf_counter()
    value = job.fn(**dict(job.kwargs), seed=job.seed)
    return value, time.perf_counter() - start


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress: ProgressCallback | None = None,
) -> list[JobResult]:
    """Run every job and return their results in submission order.

    Parameters
    ----------
    jobs : sequence of Job
    workers : int, optional
        Size of the local process pool, default :func:`default_workers`; 1 runs the jobs serially in this
        process (no pickling). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``"tcp://host:8786"``, or a LocalCluster's
        ``scheduler_address``); the jobs then run on that cluster through ``distributed.Client(address)``.
    on_progress : callable, optional
        ``on_progress(done, total, info)`` after each finished job (info: the job's name).
    """
    jobs = list(jobs)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InvalidInput(f"workers must be >= 1, got {workers}", field="workers")
    total = len(jobs)
    report = on_progress or (lambda done, total, info: None)
    outputs: list[tuple[Any, float] | None] = [None] * total
    if scheduler is not None:
        _run_dask(jobs, scheduler, outputs, report)
    elif workers == 1 or total <= 1:
        for i, job in enumerate(jobs):
            outputs[i] = _call(job)
            report(i + 1, total, job.name)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, total), initializer=_one_thread) as pool:
            pending = {pool.submit(_call, job): i for i, job in enumerate(jobs)}
            done_count = 0
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    i = pending.pop(future)
                    outputs[i] = future.result()
                    done_count += 1
                    report(done_count, total, jobs[i].name)
    return [
        JobResult(job.name, job.seed, dict(job.kwargs), out[0], out[1])
        for job, out in zip(jobs, outputs, strict=True)
        if out is not None
    ]


def _run_dask(
    jobs: list[Job], scheduler: str, outputs: list[tuple[Any, float] | None], report: ProgressCallback
) -> None:
    """Submit every job to the Dask cluster at ``scheduler`` and collect the results as they finish."""
    from distributed import Client, as_completed

    with Client(scheduler) as client:
        futures = [client.submit(_call, job, pure=False) for job in jobs]
        index = {future.key: i for i, future in enumerate(futures)}
        for done_count, future in enumerate(as_completed(futures), start=1):
            i = index[future.key]
            outputs[i] = future.result()
            report(done_count, len(jobs), jobs[i].name)
