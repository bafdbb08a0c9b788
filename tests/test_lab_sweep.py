"""The sweep runners (serial, process pool, Dask) give the same results for the same seeds, in order."""

import io

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.lab.run_cache import RunCache
from studio.lab.sweep import Job, ProgressBar, keyed_seed, run_jobs, spawn_seeds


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


def test_a_cached_sweep_continues_where_it_stopped_and_gives_the_same_results(tmp_path):
    path = tmp_path / "runs.jsonl"
    jobs = _jobs()
    first = run_jobs(jobs[:3], workers=2, cache=RunCache(path))  # cut short after 3 of 5, in a pool
    assert not any(r.cached for r in first) and len(RunCache(path)) == 3
    with path.open("a") as f:
        f.write('{"key": "torn')  # a write cut by a kill
    calls = []
    both = run_jobs(jobs, workers=1, cache=RunCache(path), on_progress=lambda d, t, i: calls.append(d))
    assert [r.cached for r in both] == [True, True, True, False, False]
    assert [r.value for r in both] == [_draw(float(i + 1), job.seed) for i, job in enumerate(jobs)]
    assert calls == [3, 4, 5]  # the cached ones are reported at once
    assert len(RunCache(path)) == 5 and all(r.cpu_s >= 0 for r in both)
    again = run_jobs(jobs, workers=2, cache=RunCache(path), run_missing=False)
    assert [r.value for r in again] == [r.value for r in both] and all(r.cached for r in again)
    assert run_jobs(jobs[3:], cache=RunCache(tmp_path / "none.jsonl"), run_missing=False) == []


def test_keyed_seeds_depend_on_the_key_only():
    assert keyed_seed(1, 5, 3) == keyed_seed(1, 5, 3) != keyed_seed(1, 3, 5)
    assert len({keyed_seed(1, s, r) for s in range(60) for r in range(10)}) == 600
    with pytest.raises(InvalidInput):
        keyed_seed(1, -1)
