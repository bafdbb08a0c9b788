"""The sweep runners (serial, process pool, Dask) give the same results for the same seeds, in order."""

import io

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.lab.sweep import Job, ProgressBar, run_jobs, spawn_seeds


def _draw(scale: float, seed: int) -> list[float]:
    """A stochastic job: three normal draws of its own generator, scaled."""
    return (scale * np.random.default_rng(seed).normal(size=3)).tolist()


def _jobs() -> list[Job]:
    return [
        Job(_draw, {"scale": float(i + 1)}, seed=s, name=f"job {i}") for i, s in enumerate(spawn_seeds(7, 5))
    ]


def test_spawned_seeds_are_stable_and_distinct():
    assert spawn_seeds(7, 5) == spawn_seeds(7, 5)
    assert len(set(spawn_seeds(7, 5))) == 5
    assert spawn_seeds(7, 3) == spawn_seeds(7, 5)[:3]
    with pytest.raises(InvalidInput):
        spawn_seeds(7, -1)


def test_serial_pool_and_dask_agree_and_record_seeds():
    distributed = pytest.importorskip("distributed")
    jobs = _jobs()
    calls = []
    serial = run_jobs(jobs, workers=1, on_progress=lambda d, t, i: calls.append((d, t)))
    pool = run_jobs(jobs, workers=2)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        dask = run_jobs(jobs, scheduler=cluster.scheduler_address)
    expected = [_draw(float(i + 1), job.seed) for i, job in enumerate(jobs)]
    for results in (serial, pool, dask):
        assert [r.value for r in results] == expected  # submission order, bit-identical
        assert [r.seed for r in results] == [job.seed for job in jobs]
        assert [r.name for r in results] == [job.name for job in jobs]
        assert [r.kwargs["scale"] for r in results] == [1.0, 2.0, 3.0, 4.0, 5.0]
        assert all(r.wall_s >= 0 for r in results)
    assert calls == [(d, 5) for d in range(1, 6)]
    # Rerunning one job from its recorded seed reproduces it.
    assert _draw(**serial[3].kwargs, seed=serial[3].seed) == serial[3].value


def test_progress_bar_draws_done_over_total():
    stream = io.StringIO()
    bar = ProgressBar("sweep", stream=stream, width=10)
    bar(1, 4, "a")
    bar(4, 4, "b")
    text = stream.getvalue()
    assert "[##........] 1/4" in text and "[##########] 4/4" in text and text.endswith("\n")


def test_workers_must_be_positive():
    with pytest.raises(InvalidInput, match="workers"):
        run_jobs(_jobs(), workers=0)
