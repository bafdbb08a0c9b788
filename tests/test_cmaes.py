"""CMA-ES (pycma) behind the relearning interface."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.improve.base import Rollout
from studio.learn.improve.registry import run


@dataclass
class Rosenbrock:
    """reward = -(1 + Rosenbrock(x)) on [-2, 2]^P, optimum at (1, ..., 1)."""

    size: int = 4
    batch_sizes: list[int] = field(default_factory=list)

    def initial_parameters(self) -> np.ndarray:
        return np.full(self.size, -1.0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(self.size, -2.0), np.full(self.size, 2.0)

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        del rng
        value = np.sum(100.0 * (params[1:] - params[:-1] ** 2) ** 2 + (1.0 - params[:-1]) ** 2)
        return Rollout(-1.0 - float(value), False, params[None, :].copy())

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        self.batch_sizes.append(len(params))
        return [self.rollout(p, rng) for p in params]


def test_cmaes_finds_the_optimum_within_bounds() -> None:
    problem = Rosenbrock()
    result = run("cmaes", problem, 6000, seed=1)
    np.testing.assert_allclose(result.best_params, np.ones(4), atol=1e-2)
    params = np.array([t.params for t in result.history])
    assert np.all(params >= -2.0) and np.all(params <= 2.0)


def test_cmaes_uses_batches_of_the_default_population() -> None:
    problem = Rosenbrock()
    result = run("cmaes", problem, 1 + 2 * 8 + 5, seed=1)
    assert problem.batch_sizes == [8, 8, 5]  # 4 + floor(3 ln 4); the last one cut to the budget
    assert result.reason == "budget" and len(result.history) == 22


@pytest.mark.parametrize("seed", [0, 5])
def test_cmaes_same_seed_same_history(seed: int) -> None:
    a = run("cmaes", Rosenbrock(), 200, seed=seed)
    b = run("cmaes", Rosenbrock(), 200, seed=seed)
    assert [t.reward for t in a.history] == [t.reward for t in b.history]
    np.testing.assert_array_equal(a.history[5].params, b.history[5].params)


def test_cmaes_popsize_and_bad_settings() -> None:
    problem = Rosenbrock()
    run("cmaes", problem, 1 + 2 * 12, seed=1, popsize=12)
    assert problem.batch_sizes == [12, 12]
    with pytest.raises(InvalidInput, match="sigma0"):
        run("cmaes", Rosenbrock(), 10, seed=1, sigma0=0.0)
    with pytest.raises(InvalidInput, match="popsize"):
        run("cmaes", Rosenbrock(), 10, seed=1, popsize=1)
