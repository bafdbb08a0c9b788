"""Run a sweep of independent jobs: serially, in a local process pool, or on a Dask distributed cluster.

A :class:`Job` is a picklable callable, its keyword arguments and its own seed; it is called as
``fn(**kwargs, seed=seed)``. The seed travels with the job and comes back in its :class:`JobResult`, so the
same seeds give the same results whichever runner computes them, and a run can be repeated job by job.

With a :class:`~studio.lab.run_cache.RunCache` every finished job is kept on disk and a rerun reuses it, so an
interrupted sweep continues. The pool's workers are forked from a fresh single-threaded server process (the
``forkserver`` start method, its jobs picklable as with ``spawn``), so it is safe with threads and numba and
a pool starts in well under a second once the server has imported the job's module. As with ``spawn``, each
worker imports the main module again: a script that runs a sweep keeps its work under
``if __name__ == "__main__":``.

Progress goes through one callback, ``on_progress(done, total, info)`` (../DESIGN.md); :class:`ProgressBar` is
the plain-text bar the command line puts on stderr.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from studio.exceptions import InvalidInput
from studio.lab.run_cache import RunCache, as_json, job_key

ProgressCallback = Callable[[int, int, str], None]
_OUTSIDE = [0.0]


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
    """What a job returned, with the seed and arguments that reproduce it, its wall and CPU time [s] and
    whether it came from the cache (computed by an earlier invocation)."""

    name: str
    seed: int
    kwargs: Mapping[str, Any]
    value: Any
    wall_s: float
    cpu_s: float = 0.0
    cached: bool = False


def spawn_seeds(seed: int, count: int) -> list[int]:
    """``count`` independent 32-bit seeds derived from ``seed`` (``SeedSequence(seed).spawn``), stable."""
    if count < 0:
        raise InvalidInput(f"count must be >= 0, got {count}", field="count")
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(count)]


def keyed_seed(seed: int, *key: int) -> int:
    """A 32-bit seed from ``seed`` and a job's own indices (start, run, ...): it does not depend on the
    order of the sweep, its size or the number of workers."""
    if any(k < 0 for k in key):
        raise InvalidInput(f"key: {key}, expected indices >= 0", field="key")
    return int(np.random.SeedSequence([int(seed), *map(int, key)]).generate_state(1)[0])


def default_workers() -> int:
    """The number of CPUs: the lab's default pool size."""
    return os.cpu_count() or 1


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
        self._first: int | None = None

    def __call__(self, done: int, total: int, info: str) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.perf_counter() - self._start
        if self._first is None:
            self._first = done - 1  # jobs already done (from a cache) when the first report came
        rate = (done - self._first) / max(elapsed, 1e-9)
        eta = f" eta {(total - done) / rate:6.0f} s" if 0 < done < total and rate > 0 else ""
        end = "\n" if done >= total else ""
        stream.write(f"\r{self.label} [{bar}] {done}/{total} {elapsed:6.1f} s{eta} {info[:48]:<48}{end}")
        stream.flush()


def outside_cpu_s() -> float:
    """CPU seconds [s] of the jobs this process had run elsewhere so far (pool workers, Dask, or an earlier
    invocation whose cached results it reused): not in its own or its children's CPU times."""
    return _OUTSIDE[0]


def _one_thread() -> None:
    """Pool initializer: one BLAS/OpenMP thread and one collision-sweep thread per worker, so ``workers``
    processes use ``workers`` cores."""
    from threadpoolctl import threadpool_limits

    from studio.sim import compiled_sweep

    threadpool_limits(1)
    compiled_sweep.THREADS = 1


def _call(job: Job) -> tuple[Any, float, float]:
    start, cpu = time.perf_counter(), time.process_time()
    value = job.fn(**dict(job.kwargs), seed=job.seed)
    return value, time.perf_counter() - start, time.process_time() - cpu


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress: ProgressCallback | None = None,
    cache: RunCache | None = None,
    run_missing: bool = True,
) -> list[JobResult]:
    """Run every job and return their results in submission order.

    Parameters
    ----------
    jobs : sequence of Job
    workers : int, optional
        Size of the local process pool (spawned processes), default :func:`default_workers`; 1 runs the jobs
        serially in this process (no pickling). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``"tcp://host:8786"``, or a LocalCluster's
        ``scheduler_address``); the jobs then run on that cluster through ``distributed.Client(address)``.
    on_progress : callable, optional
        ``on_progress(done, total, info)`` after each finished job (info: the job's name and the CPU time of
        the finished jobs so far).
    cache : RunCache, optional
        Jobs found there are not run again; each finished job is added to it before the next is reported.
        Values then come back as JSON data (tuples as lists), cached or not.
    run_missing : bool
        False runs nothing and returns the cached jobs' results only (a report of a partial sweep).
    """
    jobs = list(jobs)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InvalidInput(f"workers must be >= 1, got {workers}", field="workers")
    total = len(jobs)
    report = on_progress or (lambda done, total, info: None)
    outputs: list[tuple[Any, float, float, bool] | None] = [None] * total
    keys = [job_key(j.fn, dict(j.kwargs), j.seed) for j in jobs] if cache is not None else []
    for i, key in enumerate(keys):
        record = cache.get(key) if cache is not None else None
        if record is not None:
            outputs[i] = (record["value"], record["wall_s"], record["cpu_s"], True)
            _OUTSIDE[0] += record["cpu_s"]
    todo = [i for i in range(total) if outputs[i] is None and run_missing]
    state = {"done": sum(o is not None for o in outputs), "cpu": sum(o[2] for o in outputs if o is not None)}
    if state["done"]:
        report(state["done"], total, f"{state['done']} from the cache")

    serial = scheduler is None and (workers == 1 or len(todo) <= 1)

    def finish(i: int, out: tuple[Any, float, float]) -> None:
        value, wall, cpu = out
        _OUTSIDE[0] += 0.0 if serial else cpu
        if cache is not None:
            value = as_json(value)
            cache.add(keys[i], jobs[i].name, jobs[i].seed, value, wall, cpu)
        outputs[i] = (value, wall, cpu, False)
        state["done"] += 1
        state["cpu"] += cpu
        report(state["done"], total, f"{jobs[i].name}, cpu {state['cpu']:.0f} s")

    if scheduler is not None:
        _run_dask([jobs[i] for i in todo], scheduler, lambda k, out: finish(todo[k], out))
    elif serial:
        for i in todo:
            finish(i, _call(jobs[i]))
    else:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(sorted({jobs[i].fn.__module__ for i in todo}))
        with ProcessPoolExecutor(min(workers, len(todo)), context, initializer=_one_thread) as pool:
            pending = {pool.submit(_call, jobs[i]): i for i in todo}
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    finish(pending.pop(future), future.result())
    return [
        JobResult(job.name, job.seed, dict(job.kwargs), *out)
        for job, out in zip(jobs, outputs, strict=True)
        if out is not None
    ]


def _run_dask(
    jobs: list[Job], scheduler: str, finish: Callable[[int, tuple[Any, float, float]], None]
) -> None:
    """Submit every job to the Dask cluster at ``scheduler``; ``finish(k, output)`` as each one finishes."""
    from distributed import Client, as_completed

    with Client(scheduler) as client:
        futures = [client.submit(_call, job, pure=False) for job in jobs]
        index = {future.key: k for k, future in enumerate(futures)}
        for future in as_completed(futures):
            finish(index[future.key], future.result())
