"""scikit-learn's EM on one thread (issue 15, "Model detail: auto" fast): every BLAS and OpenMP pool that
threadpoolctl finds (NumPy's and SciPy's OpenBLAS, scikit-learn's OpenMP) is limited during the fits."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_info

from studio.learn import em
from studio.tasks import box


def _box_like(n: int = 120) -> np.ndarray:
    t = np.tile(np.linspace(0.0, 1.0, n // 4), 4)
    X = np.column_stack([t, np.sin(np.pi * t), np.cos(2.0 * t)])
    return (X - X.mean(axis=0)) / X.std(axis=0)


def _pools_during_a_fit(monkeypatch: pytest.MonkeyPatch) -> list[dict]:
    seen: list[list[dict]] = []
    m_step = GaussianMixture._m_step

    def spy(self, *args, **kwargs):
        if not seen:
            seen.append(threadpool_info())
        return m_step(self, *args, **kwargs)

    monkeypatch.setattr(GaussianMixture, "_m_step", spy)
    em.best_of_em(
        _box_like(), 3, n_init=2, reg_covar=1e-3, max_iter=100, tol=1e-3, time_column=0, random_state=0
    )
    monkeypatch.undo()
    return seen[0]


def test_every_thread_pool_is_limited_to_one_thread_during_the_fits(monkeypatch: pytest.MonkeyPatch) -> None:
    pools = _pools_during_a_fit(monkeypatch)
    assert {"blas", "openmp"} <= {pool["user_api"] for pool in pools}
    assert [pool["num_threads"] for pool in pools] == [1] * len(pools), pools


def test_a_library_loaded_after_the_first_fit_is_limited_too(monkeypatch: pytest.MonkeyPatch) -> None:
    _pools_during_a_fit(monkeypatch)
    box.demonstrate("hoap3", "right", 1, 1)  # the robot models bring the system's libgomp
    pools = _pools_during_a_fit(monkeypatch)
    assert [pool["num_threads"] for pool in pools] == [1] * len(pools), pools


def test_the_thread_pools_are_found_once_and_hold_every_loaded_blas() -> None:
    assert em.thread_pools() is em.thread_pools()
    paths = [pool["filepath"] for pool in em.thread_pools().info() if pool["user_api"] == "blas"]
    assert len(paths) >= 1
    assert len(paths) == len({pool["filepath"] for pool in threadpool_info() if pool["user_api"] == "blas"})
