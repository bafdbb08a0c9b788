"""The stacked EM (issue 15, "Model detail: auto" fast) is scikit-learn's GaussianMixture up to rounding:
same k-means++ seeds, same iterations, same fitted states."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn.cluster import kmeans_plusplus
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture

from studio.exceptions import ModelError
from studio.learn import em
from studio.tasks import box


def _box_hand(seed: int) -> np.ndarray:
    demos = box.demonstrate("hoap3", "right", 4, seed)
    X = np.concatenate([np.column_stack([d.t, d.hand_path]) for d in demos])
    return (X - X.mean(axis=0)) / X.std(axis=0)


def test_kmeans_plusplus_draws_scikit_learn_s_seeds() -> None:
    rng = np.random.default_rng(3)
    for trial in range(60):
        n, D = int(rng.integers(5, 300)), int(rng.integers(1, 9))
        K = int(rng.integers(1, min(n, 11) + 1))
        X = rng.normal(size=(n, D)) * rng.uniform(0.1, 10.0)
        if trial % 3 == 0:
            X = np.round(X, 1)  # ties among the distances
        seed = int(rng.integers(0, 1000))
        expected = kmeans_plusplus(X, K, random_state=np.random.RandomState(seed))[1]
        assert np.array_equal(em.kmeans_plusplus(X, K, np.random.RandomState(seed)), expected)


@pytest.mark.parametrize("K", [1, 3, 6, 10])
@pytest.mark.parametrize("start", [0, 1, 2])
def test_em_fits_what_scikit_learn_fits(K: int, start: int) -> None:
    Z = _box_hand(1)
    if start == 0:
        weights, means, prec_chol = em.time_binned_init(Z, K, 0, 1e-3)
        precisions = np.einsum("kij,klj->kil", prec_chol, prec_chol)
        init = {"weights_init": weights, "means_init": means, "precisions_init": precisions}
    else:
        weights, means, prec_chol = em.kmeans_plusplus_init(Z, K, 1e-3, start)
        init = {}
    reference = GaussianMixture(
        K, reg_covar=1e-3, tol=1e-3, init_params="k-means++", random_state=start, **init
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        reference.fit(Z)
    ours = em._em(Z, weights, means, prec_chol, K=K, reg_covar=1e-3, max_iter=100, tol=1e-3)
    assert ours.n_iter_ == reference.n_iter_ and ours.converged_ == reference.converged_
    np.testing.assert_allclose(ours.weights_, reference.weights_, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.means_, reference.means_, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.covariances_, reference.covariances_, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.precisions_cholesky_, reference.precisions_cholesky_, rtol=1e-9)
    assert ours.score(Z) == pytest.approx(reference.score(Z), abs=1e-9)


def test_best_of_em_keeps_the_likeliest_start_and_refuses_too_few_samples() -> None:
    Z = _box_hand(2)
    best = em.best_of_em(
        Z, 4, n_init=3, reg_covar=1e-3, max_iter=100, tol=1e-3, time_column=0, random_state=0
    )
    starts = [em.time_binned_init(Z, 4, 0, 1e-3)] + [em.kmeans_plusplus_init(Z, 4, 1e-3, i) for i in (1, 2)]
    scores = [em._em(Z, *s, K=4, reg_covar=1e-3, max_iter=100, tol=1e-3).score(Z) for s in starts]
    assert best.score(Z) == max(scores)
    with pytest.raises(ModelError, match="K=5"):
        em.best_of_em(
            Z[:4], 5, n_init=1, reg_covar=1e-3, max_iter=100, tol=1e-3, time_column=0, random_state=0
        )
