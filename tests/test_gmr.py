"""GMR (3.22)-(3.24) against closed forms, the PyPI gmr package, and the product of Gaussians (5.2.2)."""

import numpy as np
import pytest
from gmr import GMM as PyPIGMM
from scipy.stats import multivariate_normal

from studio.exceptions import InvalidInput, ModelError
from studio.learn.gmm import GMM
from studio.learn.gmr import condition, gmr, product_of_gaussians, transform_gaussians


def two_component_mixture() -> GMM:
    """A hand-built mixture over [t, y1, y2]."""
    priors = np.array([0.3, 0.7])
    means = np.array([[0.0, 1.0, -1.0], [2.0, -2.0, 0.5]])
    covariances = np.array(
        [
            [[1.0, 0.6, -0.2], [0.6, 1.5, 0.3], [-0.2, 0.3, 0.8]],
            [[0.5, -0.3, 0.1], [-0.3, 0.9, -0.2], [0.1, -0.2, 0.4]],
        ]
    )
    return GMM.from_parameters(priors, means, covariances)


def closed_form_conditional(model: GMM, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """p(y | t) written out component by component: weights, mean, moment covariance, thesis covariance."""
    weights, means, covs = [], [], []
    for p, m, S in zip(model.priors_, model.means_, model.covariances_, strict=True):
        weights.append(p * np.exp(-0.5 * (t - m[0]) ** 2 / S[0, 0]) / np.sqrt(2 * np.pi * S[0, 0]))
        means.append(m[1:] + S[1:, 0] / S[0, 0] * (t - m[0]))
        covs.append(S[1:, 1:] - np.outer(S[1:, 0], S[0, 1:]) / S[0, 0])
    h = np.array(weights) / sum(weights)
    mean = sum(hk * mk for hk, mk in zip(h, means, strict=True))
    second = sum(hk * (Sk + np.outer(mk, mk)) for hk, mk, Sk in zip(h, means, covs, strict=True))
    thesis = sum(hk**2 * Sk for hk, Sk in zip(h, covs, strict=True))
    return h, mean, second - np.outer(mean, mean), thesis


def test_gmr_equals_the_closed_form_conditional() -> None:
    model = two_component_mixture()
    t = np.linspace(-3.0, 5.0, 41)
    moment = gmr(model, t, [0], [1, 2])
    thesis = gmr(model, t[:, None], [0], [1, 2], covariance="thesis")
    for n, tn in enumerate(t):
        h, mean, cov, cov_thesis = closed_form_conditional(model, tn)
        np.testing.assert_allclose(moment.responsibilities[n], h, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(moment.mean[n], mean, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(moment.covariance[n], cov, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(thesis.covariance[n], cov_thesis, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(thesis.mean, moment.mean)


def test_moment_covariance_matches_monte_carlo() -> None:
    model = two_component_mixture()
    rng = np.random.default_rng(0)
    k = rng.choice(2, size=400_000, p=model.priors_)
    samples = np.empty((len(k), 3))
    for j in range(2):
        samples[k == j] = rng.multivariate_normal(model.means_[j], model.covariances_[j], size=(k == j).sum())
    near = np.abs(samples[:, 0] - 1.0) < 0.02
    result = gmr(model, np.array([1.0]), [0], [1, 2])
    np.testing.assert_allclose(result.mean[0], samples[near, 1:].mean(axis=0), atol=0.05)
    np.testing.assert_allclose(result.covariance[0], np.cov(samples[near, 1:].T), atol=0.08)


def test_covariance_is_symmetric_positive_definite_everywhere() -> None:
    rng = np.random.default_rng(1)
    t = np.linspace(0, 1, 60)
    X = np.vstack(
        [np.column_stack([t, np.sin(3 * t), t**2, np.cos(2 * t)]) + rng.normal(0, 0.02, (60, 4))] * 5
    )
    model = GMM(4).fit(X)
    queries = np.r_[np.linspace(-2.0, 3.0, 50), -1e6, 1e6, 1e3]
    for covariance in ("moment", "thesis"):
        result = gmr(model, queries, [0], [1, 2, 3], covariance=covariance)
        assert np.all(np.isfinite(result.mean)) and np.all(np.isfinite(result.covariance))
        np.testing.assert_array_equal(result.covariance, np.swapaxes(result.covariance, 1, 2))
        assert np.linalg.eigvalsh(result.covariance).min() > 0
        np.testing.assert_allclose(result.responsibilities.sum(axis=1), 1.0)
    far = gmr(model, np.array([[5.0, -5.0], [1e4, 1e4]]), [1, 2], [0, 3])
    assert np.all(np.isfinite(far.mean)) and np.linalg.eigvalsh(far.covariance).min() > 0


def test_one_component_gmr_is_linear_regression() -> None:
    rng = np.random.default_rng(2)
    x = rng.normal(size=(500, 2))  # e.g. position and velocity
    y = x @ np.array([[1.5, -0.5], [0.3, 2.0]]) + np.array([0.2, -1.0]) + rng.normal(0, 0.1, (500, 2))
    model = GMM(1, reg_covar=1e-12, time_column=None).fit(np.column_stack([x, y]))
    design = np.column_stack([np.ones(len(x)), x])
    coefficients, *_ = np.linalg.lstsq(design, y, rcond=None)
    queries = rng.normal(size=(20, 2)) * 3
    result = gmr(model, queries, [0, 1], [2, 3])
    np.testing.assert_allclose(result.mean, np.column_stack([np.ones(20), queries]) @ coefficients, atol=1e-8)
    residual = y - design @ coefficients
    np.testing.assert_allclose(result.covariance[0], residual.T @ residual / len(y), atol=1e-8)
    np.testing.assert_allclose(
        result.covariance, np.broadcast_to(result.covariance[0], (20, 2, 2)), atol=1e-14
    )


def test_mean_matches_the_pypi_gmr_package() -> None:
    rng = np.random.default_rng(3)
    t = np.tile(np.linspace(0, 1, 100), 6)
    X = np.column_stack([t, np.sin(2 * np.pi * t), t**3, np.cos(np.pi * t), t]) + rng.normal(
        0, 0.02, (600, 5)
    )
    model = GMM(5).fit(X)
    queries = np.linspace(-0.2, 1.2, 100)
    ours = condition(model, [0], [1, 2, 3, 4]).predict(queries)
    theirs = PyPIGMM(5, model.priors_, model.means_, model.covariances_).predict(
        np.array([0]), queries[:, None]
    )
    np.testing.assert_allclose(ours.mean, theirs, rtol=1e-10, atol=1e-12)


def test_derivative_of_mean_wrt_output_means_is_the_responsibility() -> None:
    model = two_component_mixture()
    t = np.linspace(-1.0, 3.0, 9)
    base = gmr(model, t, [0], [1, 2])
    eps = 1e-6
    for k in range(2):
        means = model.means_.copy()
        means[k, 2] += eps
        moved = gmr(GMM.from_parameters(model.priors_, means, model.covariances_), t, [0], [1, 2])
        np.testing.assert_allclose(
            (moved.mean - base.mean)[:, 1] / eps, base.responsibilities[:, k], atol=1e-6
        )
        np.testing.assert_allclose(moved.mean[:, 0], base.mean[:, 0], atol=1e-14)


def test_condition_is_reusable_and_rejects_bad_input() -> None:
    model = two_component_mixture()
    conditional = condition(model, [0], [2])
    t = np.linspace(0, 1, 5)
    np.testing.assert_array_equal(conditional.predict(t).mean, gmr(model, t, [0], [2]).mean)
    with pytest.raises(InvalidInput, match="finite"):
        conditional.predict(np.array([0.0, np.nan]))
    with pytest.raises(InvalidInput, match="x_in"):
        conditional.predict(np.zeros((3, 2)))
    with pytest.raises(InvalidInput, match="disjoint"):
        condition(model, [0, 1], [1])
    with pytest.raises(InvalidInput, match="0..2"):
        condition(model, [0], [3])
    with pytest.raises(InvalidInput, match="covariance"):
        conditional.predict(t, covariance="exact")  # type: ignore[arg-type]


def test_product_of_gaussians_1d_closed_form() -> None:
    m1, s1, m2, s2 = (
        np.array([[1.0], [-2.0]]),
        np.array([[[0.5]], [[4.0]]]),
        np.array([[3.0], [0.0]]),
        np.array([[[2.0]], [[1.0]]]),
    )
    mean, cov = product_of_gaussians([m1, m2], [s1, s2])
    v1, v2 = s1[:, 0, 0], s2[:, 0, 0]
    np.testing.assert_allclose(cov[:, 0, 0], v1 * v2 / (v1 + v2))
    np.testing.assert_allclose(mean[:, 0], (m1[:, 0] * v2 + m2[:, 0] * v1) / (v1 + v2))


def test_product_of_gaussians_is_the_normalised_density_product() -> None:
    rng = np.random.default_rng(4)
    A1, A2 = rng.normal(size=(2, 3, 3))
    S1, S2 = A1 @ A1.T + np.eye(3), A2 @ A2.T + 0.5 * np.eye(3)
    m1, m2 = rng.normal(size=(2, 3))
    mean, cov = product_of_gaussians([m1[None], m2[None]], [S1[None], S2[None]])
    points = rng.normal(size=(5, 3))
    log_ratio = (
        multivariate_normal(m1, S1).logpdf(points)
        + multivariate_normal(m2, S2).logpdf(points)
        - multivariate_normal(mean[0], cov[0]).logpdf(points)
    )
    np.testing.assert_allclose(log_ratio, log_ratio[0])  # The product is proportional to N(mean, cov).


def test_transform_gaussians_for_a_time_indexed_frame() -> None:
    angle = 0.3
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    A = np.block([[np.ones((1, 1)), np.zeros((1, 2))], [np.zeros((2, 1)), R]])
    b = np.array([0.0, 0.5, -1.0])
    means, covs = np.array([[1.0, 1.0, 0.0]]), np.diag([0.1, 2.0, 0.5])[None]
    world_means, world_covs = transform_gaussians(means, covs, A, b)
    np.testing.assert_allclose(world_means[0], [1.0, 0.5 + np.cos(angle), -1.0 + np.sin(angle)])
    np.testing.assert_allclose(world_covs[0][1:, 1:], R @ np.diag([2.0, 0.5]) @ R.T)
    np.testing.assert_allclose(world_covs[0][0], [0.1, 0.0, 0.0])


def test_unfitted_model_is_rejected() -> None:
    with pytest.raises(ModelError, match="not fitted"):
        gmr(GMM(2), np.zeros(3), [0], [1])
