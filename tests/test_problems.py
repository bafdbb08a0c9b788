"""Chapter-5 relearning problems: repulsor parameters (5.3.2) and learned-DS centres (5.5.1)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, ModulatedDS, Repulsor, integrate
from studio.learn.gmm import GMM
from studio.learn.improve.base import RelearningProblem
from studio.learn.improve.problems import LearnedDSProblem, RepulsorProblem
from studio.learn.improve.registry import run
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS

START, GOAL = np.zeros(2), np.array([1.0, 0.0])


def _repulsor_problem() -> RepulsorProblem:
    s = np.linspace(0.0, 1.0, 100)[:, None]
    ds = PotentialFieldDS(START + (3 * s**2 - 2 * s**3) * (GOAL - START))
    weak = Repulsor(np.array([0.5, 0.02]), 0.05**2 * np.eye(2), amplitude=1.0, radius=0.08)
    return RepulsorProblem(ds, START, GOAL, [weak])


def test_taguchi_learns_a_repulsor_that_avoids_the_obstacle() -> None:
    problem = _repulsor_problem()
    assert isinstance(problem, RelearningProblem)
    initial = problem.rollout(problem.initial_parameters(), np.random.default_rng(0))
    assert initial.info["collided"]
    np.testing.assert_allclose(problem.initial_parameters(), [1.0, 0.05])
    result = run("taguchi", problem, 300, seed=0, stop_on_success=False)
    assert result.success and result.best_reward > initial.reward + 40.0
    lower, upper = problem.bounds()
    assert np.all(result.best_params >= lower) and np.all(result.best_params <= upper)
    (learned,) = problem.repulsors(result.best_params)
    np.testing.assert_allclose(learned.covariance, result.best_params[1] ** 2 * np.eye(2))


def test_repulsor_problem_needs_an_obstacle() -> None:
    ds = PotentialFieldDS(np.zeros((10, 2)))
    with pytest.raises(InvalidInput, match="obstacle"):
        RepulsorProblem(ds, START, GOAL, [])


@pytest.fixture(scope="module")
def learned() -> LearnedDS:
    rng = np.random.default_rng(0)
    vite = ModulatedDS(alpha=4.0, beta=1.0)  # slow demonstrations: accelerations near 1 m/s^2
    rows = []
    for start in rng.uniform(-0.05, 0.05, (8, 2)) + np.array([0.3, 0.0]):
        trajectory = integrate(vite, vite.initial_state(start), Context(np.zeros(2)), 400)
        acceleration = np.diff(trajectory.velocity, axis=0) / vite.dt
        rows.append(np.column_stack([trajectory.position[:-1], trajectory.velocity[:-1], acceleration])[::4])
    return LearnedDS(
        GMM(n_components=5, n_init=1, time_column=None, random_state=0).fit(np.concatenate(rows))
    )


def test_no_learning_when_the_learned_ds_reaches_the_goal(learned: LearnedDS) -> None:
    problem = LearnedDSProblem(learned, np.array([0.3, 0.0]), np.zeros(2), n_steps=400)
    result = run("taguchi", problem, 100, seed=0)
    assert result.reason == "success" and len(result.history) == 1


def test_taguchi_improves_the_learned_ds_centres_around_an_obstacle(learned: LearnedDS) -> None:
    obstacle = Repulsor(np.array([0.15, 0.0]), np.eye(2), 0.0, radius=0.03)
    problem = LearnedDSProblem(learned, np.array([0.3, 0.0]), np.zeros(2), [obstacle], n_steps=400)
    lower, upper = problem.bounds()
    np.testing.assert_array_equal(upper, 1.0)  # +-1 m/s^2 (5.5.1)
    np.testing.assert_array_equal(lower, -1.0)
    initial = problem.rollout(problem.initial_parameters(), np.random.default_rng(0))
    assert initial.info["collided"]
    result = run("taguchi", problem, 100, seed=0, max_iterations=1)
    assert len(result.history) == 1 + 27 + 1  # L27 for 10 parameters, plus the confirmation run
    assert result.best_reward > initial.reward + 5.0
