"""PCA latent space (3.48)-(3.50) with the automatic dimension of table 3.1."""

import json

import numpy as np
import pytest

from studio.exceptions import InvalidInput, ModelError
from studio.learn.latent import LatentSpace


def plane_in_5d(n: int = 300, noise: float = 1e-3, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    basis, _ = np.linalg.qr(rng.normal(size=(5, 2)))  # Orthonormal (5, 2).
    X = rng.normal(size=(n, 2)) * [3.0, 1.0] @ basis.T + [1.0, -2.0, 0.5, 0.0, 4.0]
    return X + rng.normal(0, noise, X.shape), basis


def test_data_on_a_plane_in_5d_has_latent_dimension_2() -> None:
    X, basis = plane_in_5d()
    space = LatentSpace().fit(X)
    assert space.n_components_ == 2
    assert space.components_.shape == (5, 2)
    np.testing.assert_allclose(space.components_.T @ space.components_, np.eye(2), atol=1e-12)
    # The latent directions span the plane: projecting the basis onto them loses nothing.
    np.testing.assert_allclose(np.linalg.norm(space.components_.T @ basis, axis=0), 1.0, atol=1e-5)
    np.testing.assert_allclose(space.reconstruct(space.project(X)), X, atol=5e-3)
    assert space.explained_variance_ratio_.sum() > 0.999
    np.testing.assert_allclose(space.explained_variance_, [9.0, 1.0], rtol=0.2)


def test_threshold_and_fixed_dimension() -> None:
    rng = np.random.default_rng(1)
    X = rng.normal(size=(2000, 4)) * [10.0, 3.0, 1.0, 0.1]  # Variance ratios ~ 0.908, 0.082, 0.009, 0.0001.
    assert LatentSpace(0.9).fit(X).n_components_ == 1
    assert LatentSpace(0.98).fit(X).n_components_ == 2
    assert LatentSpace(0.995).fit(X).n_components_ == 3
    assert LatentSpace(1.0).fit(X).n_components_ == 4
    assert LatentSpace(n_components=3).fit(X).n_components_ == 3


def test_uncentred_form_of_3_48() -> None:
    rng = np.random.default_rng(2)
    velocities = rng.normal(size=(200, 1)) @ np.array([[1.0, 2.0, -1.0]])
    space = LatentSpace(center=False).fit(velocities)
    np.testing.assert_array_equal(space.mean_, np.zeros(3))
    assert space.n_components_ == 1
    np.testing.assert_allclose(space.components_[:, 0], np.array([1.0, 2.0, -1.0]) / np.sqrt(6), atol=1e-12)
    np.testing.assert_allclose(space.components_ @ space.project(velocities).T, velocities.T, atol=1e-12)


def test_zero_variance_gives_a_finite_one_dimensional_space() -> None:
    space = LatentSpace().fit(np.tile([0.2, -0.1, 0.4], (10, 1)))
    assert space.n_components_ == 1
    assert np.all(np.isfinite(space.components_)) and np.all(np.isfinite(space.explained_variance_ratio_))
    np.testing.assert_allclose(space.reconstruct(space.project([[0.2, -0.1, 0.4]])), [[0.2, -0.1, 0.4]])


def test_json_round_trip_is_exact() -> None:
    X, _ = plane_in_5d()
    space = LatentSpace().fit(X)
    back = LatentSpace.from_dict(json.loads(json.dumps(space.to_dict())))
    assert back.to_dict() == space.to_dict()
    np.testing.assert_array_equal(back.project(X), space.project(X))


def test_bad_input() -> None:
    with pytest.raises(InvalidInput, match="finite"):
        LatentSpace().fit(np.array([[0.0, np.nan], [1.0, 2.0]]))
    with pytest.raises(InvalidInput, match="n_samples >= 2"):
        LatentSpace().fit(np.zeros((1, 3)))
    with pytest.raises(InvalidInput, match="variance_explained"):
        LatentSpace(1.5).fit(np.eye(3))
    with pytest.raises(InvalidInput, match=r"1\.\.3"):
        LatentSpace(n_components=4).fit(np.eye(3))
    with pytest.raises(ModelError, match="not fitted"):
        LatentSpace().project(np.eye(3))
    with pytest.raises(InvalidInput, match="schema_version"):
        LatentSpace.from_dict({"schema_version": 7})
