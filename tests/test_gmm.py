"""GMM (3.18)-(3.21): model selection, units, serialisation and bad input."""

import json

import numpy as np
import pytest
from scipy.stats import multivariate_normal
from sklearn.exceptions import ConvergenceWarning

from studio.exceptions import DemonstrationError, InvalidInput, ModelError
from studio.learn.gmm import GMM


def blobs(K: int, n: int = 150, seed: int = 0) -> np.ndarray:
    """K well-separated Gaussian clusters in 3-D (centres 10 apart, unit-ish covariances)."""
    rng = np.random.default_rng(seed)
    centres = (
        10.0 * np.eye(3, K).T
        if K <= 3
        else 10.0 * rng.permutation(np.indices((3, 3, 3)).reshape(3, -1).T)[:K]
    )
    return np.vstack([c + rng.normal(size=(n, 3)) @ np.diag([1.0, 0.5, 0.8]) for c in centres])


def demonstrations(n_demos: int = 8, T: int = 100, seed: int = 0) -> tuple[np.ndarray, list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, T)
    trajs = [
        np.column_stack(
            [np.sin(np.pi * t) + rng.normal(0, 0.05), np.cos(np.pi * t) * (1 + rng.normal(0, 0.05))]
        )
        + rng.normal(0, 0.01, (T, 2))
        for _ in range(n_demos)
    ]
    return t, trajs


@pytest.mark.parametrize("K", [3, 5])
def test_bic_picks_the_true_number_of_clusters(K: int) -> None:
    model = GMM("auto", max_components=8, time_column=None).fit(blobs(K))
    assert model.n_components_ == K
    assert min(model.bic_, key=model.bic_.get) == K
    assert sorted(model.bic_) == list(range(1, 9))
    assert model.converged_


def test_heldout_selection_picks_the_true_number_of_clusters() -> None:
    model = GMM("auto", max_components=6, selection="heldout", time_column=None).fit(blobs(3))
    assert model.n_components_ == 3
    assert model.heldout_[3] > model.heldout_[2] + 0.5
    assert model.bic_ == {}


def test_heldout_leaves_demonstrations_out() -> None:
    t, trajs = demonstrations()
    model = GMM("auto", max_components=6, selection="heldout").fit_demonstrations(t, trajs)
    assert 2 <= model.n_components_ <= 6
    assert all(np.isfinite(v) for v in model.heldout_.values())


def test_parameters_are_in_original_units() -> None:
    t, trajs = demonstrations()
    model = GMM(4).fit_demonstrations(t, trajs)
    scale, shift = np.array([10.0, 1000.0, 0.01]), np.array([5.0, -3.0, 100.0])
    scaled = GMM(4).fit_demonstrations(t * scale[0] + shift[0], [x * scale[1:] + shift[1:] for x in trajs])
    np.testing.assert_allclose(scaled.means_, model.means_ * scale + shift, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(scaled.covariances_, model.covariances_ * np.outer(scale, scale), rtol=1e-5)
    np.testing.assert_allclose(scaled.priors_, model.priors_, atol=1e-9)


def test_time_binned_initialisation_orders_components_in_time() -> None:
    t, trajs = demonstrations()
    model = GMM(5).fit_demonstrations(t, trajs)
    assert np.all(np.diff(model.means_[:, 0]) > 0)
    np.testing.assert_allclose(model.priors_.sum(), 1.0)
    np.testing.assert_allclose(model.priors_, 0.2, atol=0.05)


def test_pairs_and_common_time_agree_and_groups_are_inferred() -> None:
    t, trajs = demonstrations()
    a = GMM("auto").fit_demonstrations(t, trajs)
    b = GMM("auto").fit_demonstrations(None, [(t, x) for x in trajs])
    c = GMM("auto").fit(np.vstack([np.column_stack([t, x]) for x in trajs]))  # Groups from time restarts.
    np.testing.assert_array_equal(a.means_, b.means_)
    np.testing.assert_array_equal(a.means_, c.means_)
    assert a.bic_ == c.bic_


def test_score_samples_is_the_mixture_log_density() -> None:
    X = blobs(3)
    model = GMM(3, time_column=None).fit(X)
    density = sum(
        p * multivariate_normal(m, S).pdf(X[:20])
        for p, m, S in zip(model.priors_, model.means_, model.covariances_, strict=True)
    )
    np.testing.assert_allclose(model.score_samples(X[:20]), np.log(density), rtol=1e-10)
    np.testing.assert_allclose(model.score(X[:20]), np.log(density).mean(), rtol=1e-10)


def test_json_round_trip_is_exact() -> None:
    t, trajs = demonstrations()
    model = GMM("auto", max_components=5).fit_demonstrations(t, trajs)
    back = GMM.from_dict(json.loads(json.dumps(model.to_dict())))
    assert back.to_dict() == model.to_dict()
    np.testing.assert_array_equal(back.covariances_, model.covariances_)
    assert back.bic_ == model.bic_ and back.n_components_ == model.n_components_
    assert back.get_params() == model.get_params()
    with pytest.raises(InvalidInput, match="schema_version"):
        GMM.from_dict({**model.to_dict(), "schema_version": 2})


def test_identical_demonstrations_give_a_finite_regularised_model() -> None:
    t, trajs = demonstrations(1)
    model = GMM("auto").fit_demonstrations(t, trajs * 6)
    assert np.all(np.isfinite(model.covariances_)) and np.all(np.isfinite(model.means_))
    assert np.linalg.eigvalsh(model.covariances_).min() > 0
    # Minimum time variance: a quarter of a time slice's standard deviation.
    K, time_std = model.n_components_, np.concatenate([t] * 6).std()
    assert np.all(model.covariances_[:, 0, 0] >= (0.25 / K * time_std) ** 2 * (1 - 1e-9))


def test_constant_dimension_is_regularised() -> None:
    t, trajs = demonstrations()
    model = GMM(3).fit_demonstrations(t, [np.column_stack([x, np.full(len(t), 0.3)]) for x in trajs])
    assert np.all(np.isfinite(model.covariances_))
    np.testing.assert_allclose(model.means_[:, 3], 0.3)
    assert np.linalg.eigvalsh(model.covariances_).min() > 0


def test_bad_input() -> None:
    X = blobs(3)
    with pytest.raises(InvalidInput, match="finite"):
        GMM(2).fit(np.where(np.arange(X.size).reshape(X.shape) == 5, np.nan, X))
    with pytest.raises(InvalidInput, match="at least 2 samples"):
        GMM(1).fit(X[:1])
    with pytest.raises(InvalidInput, match=r"n_components=5 .*accepted range 1\.\.4"):
        GMM(5).fit(X[:4])
    with pytest.raises(ModelError, match=r"n_components=3 .*accepted range 1\.\.2"):
        GMM(3).fit(np.array([[0.0, 1.0], [0.0, 1.0], [1.0, 2.0], [1.0, 2.0]]))
    with pytest.raises(InvalidInput, match="selection"):
        GMM(2, selection="aic").fit(X)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="n_components"):
        GMM(0).fit(X)
    with pytest.raises(InvalidInput, match="time_column"):
        GMM(2, time_column=3).fit(X)
    with pytest.raises(ModelError, match="not fitted"):
        GMM(2).score_samples(X)
    with pytest.raises(DemonstrationError, match="at least 1"):
        GMM(2).fit_demonstrations(np.linspace(0, 1, 10), [])
    with pytest.raises(DemonstrationError, match="trajectories"):
        GMM(2).fit_demonstrations(np.linspace(0, 1, 10), [np.zeros((9, 2))])
    with pytest.raises(InvalidInput, match="priors"):
        GMM.from_parameters([0.5, 0.6], np.zeros((2, 2)), np.stack([np.eye(2)] * 2))
    with pytest.raises(ModelError, match="positive definite"):
        GMM.from_parameters([1.0], np.zeros((1, 2)), -np.eye(2)[None])


def test_fit_does_not_change_parameters() -> None:
    model = GMM("auto", max_components=4, time_column=None)
    before = model.get_params()
    model.fit(blobs(3))
    assert model.get_params() == before


def test_bic_is_in_the_data_units_for_given_and_chosen_k() -> None:
    X = blobs(3) * 100.0
    chosen = GMM("auto", max_components=4, time_column=None).fit(X)
    given = GMM(3, time_column=None).fit(X)
    assert given.bic_[3] == pytest.approx(chosen.bic_[3], rel=1e-6)
    np.testing.assert_allclose(given.means_, chosen.means_)


def test_non_convergence_warns_and_is_recorded() -> None:
    t, trajs = demonstrations()
    with pytest.warns(ConvergenceWarning, match="max_iter"):
        model = GMM(6, max_iter=1).fit_demonstrations(t, trajs)
    assert model.converged_ is False
    assert np.all(np.isfinite(model.covariances_))
