"""Extended Taguchi method (thesis 4.36-4.48) on separable problems."""

from dataclasses import dataclass

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.improve.base import Rollout
from studio.learn.improve.registry import run
from studio.learn.improve.taguchi import (
    acceleration_bounds,
    response_table,
    signal_to_noise,
    speed_limit_bounds,
)


@dataclass
class Quadratic:
    """Separable quadratic fitness f = 1 + sum_i w_i (x_i - x*_i)^2 on a box; reward = -f."""

    optimum: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    batches: int = 0

    def initial_parameters(self) -> np.ndarray:
        return self.lower + 0.1 * (self.upper - self.lower)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.lower, self.upper

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        del rng
        weights = np.arange(1, len(params) + 1)
        f = 1.0 + float(weights @ (params - self.optimum) ** 2)
        return Rollout(-f, False, params[None, :].copy())

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        self.batches += 1
        return [self.rollout(p, rng) for p in params]


def _quadratic(size: int = 10) -> Quadratic:
    rng = np.random.default_rng(7)
    lower, upper = -rng.uniform(1.0, 3.0, size), rng.uniform(1.0, 3.0, size)
    return Quadratic(rng.uniform(0.8 * lower, 0.8 * upper), lower, upper)


def test_taguchi_finds_the_optimum_of_a_separable_quadratic_in_10_parameters() -> None:
    problem = _quadratic()
    result = run("taguchi", problem, 2000, seed=0, tolerance=1e-9)
    assert result.reason == "converged"
    np.testing.assert_allclose(result.best_params, problem.optimum, atol=1e-2)
    assert result.best_reward == pytest.approx(-1.0, abs=1e-3)


def test_each_iteration_costs_rows_plus_one_and_uses_batches() -> None:
    problem = _quadratic()
    result = run("taguchi", problem, 2000, seed=0, array="L54", max_iterations=3, tolerance=0.0)
    assert len(result.history) == 1 + 3 * 55
    assert problem.batches == 3
    first_batch = np.array([t.params for t in result.history[1:55]])
    centre = 0.5 * (problem.lower + problem.upper)
    spread = 0.25 * (problem.upper - problem.lower)
    for j in range(10):  # levels of iteration 1: centre and centre +- range / 4 (4.36-4.39)
        np.testing.assert_allclose(np.unique(first_batch[:, j]), centre[j] + spread[j] * np.array([-1, 0, 1]))


def test_levels_are_clipped_to_the_bounds() -> None:
    problem = Quadratic(np.array([2.9, -2.9]), np.array([-3.0, -3.0]), np.array([3.0, 3.0]))
    result = run("taguchi", problem, 600, seed=0, tolerance=0.0)  # never converged: runs the budget
    params = np.array([t.params for t in result.history[1:]])
    assert np.all(params >= problem.lower) and np.all(params <= problem.upper)
    np.testing.assert_allclose(result.best_params, problem.optimum, atol=1e-2)


def test_signal_to_noise_and_response_table() -> None:
    np.testing.assert_allclose(signal_to_noise(np.array([1.0, 10.0, 0.1])), [0.0, -20.0, 20.0])
    assert np.isfinite(signal_to_noise(np.array([0.0])))[0]
    levels = np.array([[0, 1], [1, 2], [2, 0], [0, 0], [1, 1], [2, 2]])
    eta = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_allclose(response_table(levels, eta), [[2.5, 3.5], [3.5, 3.0], [4.5, 4.0]])  # (4.43)


def test_bounds_helpers() -> None:
    lower, upper = speed_limit_bounds(np.array([1.0, 2.0]), 3)
    np.testing.assert_allclose(upper, [1, 2, 1, 2, 1, 2])
    np.testing.assert_allclose(lower, -upper)
    lower, upper = acceleration_bounds(3, 4)
    assert lower.shape == (12,) and np.all(upper == 1.0) and np.all(lower == -1.0)


def test_same_seed_same_history() -> None:
    a = run("taguchi", _quadratic(), 200, seed=3)
    b = run("taguchi", _quadratic(), 200, seed=3)
    assert [t.reward for t in a.history] == [t.reward for t in b.history]


def test_bad_settings_are_rejected() -> None:
    with pytest.raises(InvalidInput, match="reduction"):
        run("taguchi", _quadratic(), 100, seed=0, reduction=1.5)
    with pytest.raises(InvalidInput, match="3-level columns"):
        run("taguchi", _quadratic(), 100, seed=0, array="L9")


def test_levels_can_start_from_the_initial_parameters() -> None:
    problem = _quadratic()
    result = run("taguchi", problem, 2000, seed=0, centre="initial", max_iterations=1)
    first_batch = np.array([t.params for t in result.history[1:28]])  # L27 for 10 parameters
    np.testing.assert_allclose(np.median(first_batch, axis=0), problem.initial_parameters())
    with pytest.raises(InvalidInput, match="centre"):
        run("taguchi", problem, 100, seed=0, centre="best")
