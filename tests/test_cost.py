"""The cost H of (3.25)-(3.29) and the covariance-weighted metric of (3.41)-(3.42)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.cost import (
    frame_alphas,
    frame_cost,
    precision,
    relevance,
    total_cost,
    transform,
    variable_weights,
    weighted_metric,
)


def test_transform_is_3_28() -> None:
    np.testing.assert_allclose(transform([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0], 0.0, 1.0), [1, 1, 0.75, 0.5, 0, 0])
    np.testing.assert_allclose(transform([2.0, 3.0], [1.0, 1.0], [3.0, 5.0]), [0.5, 0.5])


def test_variable_weights_follow_the_variance() -> None:
    steps = 50
    variance = np.column_stack(
        [np.full(steps, 1e-6), np.full(steps, 0.25), np.full(steps, 4.0), np.ones(steps)]
    )
    w = variable_weights(variance, scale=[1.0, 1.0, 1.0, 0.0])
    np.testing.assert_allclose(w, [1.0 - 1e-3, 0.5, 0.0, 1.0])  # the last variable never varies at all
    # The mean inverse variance (3.27): one tightly constrained instant makes the variable matter.
    variance[10, 2] = 1e-4
    assert variable_weights(variance, [1.0, 1.0, 1.0, 0.0])[2] > 0.8
    np.testing.assert_allclose(relevance(variance[:, :2], [1.0, 1.0]), np.full(steps, (0.999 + 0.5) / 2))


def test_frame_cost_is_3_25_3_26() -> None:
    target = np.zeros((10, 2))
    assert frame_cost(target, target, [1.0, 1.0], [1.0, 1.0]) == 0.0
    reproduction = np.column_stack([np.full(10, 0.5), np.full(10, 3.0)])
    # e = (0.5, 3): H_i = (0.5, 1); (1/d) sum_i w_i H_i = (0.5 * 0.5 + 1.0 * 1.0) / 2.
    assert frame_cost(reproduction, target, [0.5, 1.0], [1.0, 1.0]) == pytest.approx(0.625)
    batch = np.stack([target, reproduction])
    np.testing.assert_allclose(frame_cost(batch, target, [0.5, 1.0], [1.0, 1.0]), [0.0, 0.625])


def test_frame_alphas_validate_and_renormalise() -> None:
    alphas = {"joints": 0.2, "hand": 0.3, "object:cup": 0.5}
    everything = dict.fromkeys(alphas, True)
    assert frame_alphas(alphas, everything) == pytest.approx(alphas)
    kept = frame_alphas(alphas, {"joints": True, "hand": True, "object:cup": False})
    assert kept == pytest.approx({"joints": 0.4, "hand": 0.6, "object:cup": 0.0})
    with pytest.raises(InvalidInput, match="sum to 1"):
        frame_alphas({"joints": 0.5, "hand": 0.6}, everything)
    with pytest.raises(InvalidInput, match=r"\[0, 1\]"):
        frame_alphas({"joints": -0.5, "hand": 1.5}, everything)
    with pytest.raises(InvalidInput, match="missing"):
        frame_alphas({"joints": 0.0, "object:cup": 1.0}, {"joints": True, "object:cup": False})
    assert total_cost({"joints": 0.5, "hand": 1.0}, {"joints": 0.4, "hand": 0.6}) == pytest.approx(0.8)


def test_precision_and_weighted_metric() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 3, 3))
    covariance = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(3)
    w = precision(covariance, reg=0.0)
    np.testing.assert_allclose(w @ covariance, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-9)
    singular = np.zeros((2, 3, 3))
    assert np.all(np.isfinite(precision(singular)))
    r = rng.normal(size=(5, 3))
    expected = [r[t] @ w[t] @ r[t] for t in range(5)]
    np.testing.assert_allclose(weighted_metric(r, np.zeros((5, 3)), w), expected)
