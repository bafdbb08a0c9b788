"""The relearning interface run(method, problem, budget, seed, on_trial, cancel) on a toy reaching problem."""

import dataclasses
import threading

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.gmm import GMM
from studio.learn.gmr import gmr
from studio.learn.improve.base import (
    BatchProblem,
    ExploringProblem,
    RelearningProblem,
    Rollout,
    Trial,
)
from studio.learn.improve.policy import GMRPolicy, toy_reaching_problem
from studio.learn.improve.registry import run

METHODS = ["nac", "taguchi", "cmaes"]
BUDGET = 1000


@pytest.fixture(scope="module")
def problem():
    return toy_reaching_problem()


def test_the_toy_problem_satisfies_the_protocols(problem) -> None:
    assert isinstance(problem, RelearningProblem)
    assert isinstance(problem, ExploringProblem)
    assert isinstance(problem, BatchProblem)


def test_the_plain_ds_is_blocked_by_the_obstacle(problem) -> None:
    rollout = problem.rollout(problem.initial_parameters(), np.random.default_rng(0))
    assert not rollout.success and rollout.info["collided"]
    assert rollout.info["final_distance"] > 0.5


def test_batch_rollouts_equal_single_rollouts(problem) -> None:
    rng = np.random.default_rng(0)
    params = problem.initial_parameters() + rng.normal(scale=0.5, size=(4, problem.policy.n_parameters))
    batch = problem.rollout_batch(params, rng)
    for row, rollout in zip(params, batch, strict=True):
        single = problem.rollout(row, rng)
        assert single.reward == pytest.approx(rollout.reward, abs=1e-9)
        assert single.success == rollout.success


@pytest.mark.parametrize("method", METHODS)
def test_each_method_finds_a_collision_free_success_on_the_toy(problem, method: str) -> None:
    result = run(method, problem, BUDGET, seed=1, stop_on_success=False, reward_threshold=-10.0)
    assert result.success and result.reason == "reward threshold"
    assert result.best_reward > -10.0
    assert len(result.history) < BUDGET
    best = problem.rollout(result.best_params, np.random.default_rng(0))
    assert best.success and not best.info["collided"]
    clearance = np.linalg.norm(best.trajectory - problem.obstacles[0].centre, axis=1).min()
    assert clearance >= problem.obstacles[0].radius
    assert np.linalg.norm(best.trajectory[-1] - problem.goal) < problem.tolerance


@pytest.mark.parametrize("method", METHODS)
def test_no_learning_when_the_plain_ds_succeeds(method: str) -> None:
    free = toy_reaching_problem(obstacle=None)
    result = run(method, free, BUDGET, seed=0)
    assert len(result.history) == 1 and result.reason == "success"
    np.testing.assert_array_equal(result.best_params, free.initial_parameters())
    on = run(method, free, BUDGET, seed=0, stop_on_success=False, stop_if_first_succeeds=True)
    assert len(on.history) == 1 and on.reason == "success"  # the whole budget only for what fails
    assert len(run(method, free, 12, seed=0, stop_on_success=False).history) > 1


def test_stop_if_first_succeeds_still_relearns_a_blocked_ds(problem) -> None:
    result = run("taguchi", problem, BUDGET, seed=0, stop_on_success=False, stop_if_first_succeeds=True)
    assert not result.history[0].success and len(result.history) > 1 and result.success


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_history(problem, method: str) -> None:
    a = run(method, problem, 120, seed=3, stop_on_success=False)
    b = run(method, problem, 120, seed=3, stop_on_success=False)
    assert [t.reward for t in a.history] == [t.reward for t in b.history]
    assert len(a.history) == 120 and a.reason == "budget"
    np.testing.assert_array_equal(a.best_params, b.best_params)


def test_on_trial_sees_every_trial_in_order(problem) -> None:
    seen: list[Trial] = []
    result = run("taguchi", problem, 60, seed=0, on_trial=seen.append, stop_on_success=False)
    assert [t.index for t in seen] == list(range(60))
    assert seen == result.history
    np.testing.assert_array_equal(seen[0].params, problem.initial_parameters())
    assert seen[0].trajectory.shape == (problem.n_steps + 1, 2)


@pytest.mark.parametrize("method", METHODS)
def test_cancel_stops_between_trials_and_keeps_the_best_so_far(problem, method: str) -> None:
    cancel = threading.Event()

    def on_trial(trial: Trial) -> None:
        if trial.index == 24:
            cancel.set()

    result = run(method, problem, BUDGET, seed=2, on_trial=on_trial, cancel=cancel, stop_on_success=False)
    assert result.reason == "cancelled" and len(result.history) == 25
    candidates = [t for t in result.history if not t.exploratory]
    best = max(candidates, key=lambda t: (t.success, t.reward))
    assert result.best_reward == best.reward
    np.testing.assert_array_equal(result.best_params, best.params)


def test_cancelled_before_the_first_trial(problem) -> None:
    cancel = threading.Event()
    cancel.set()
    result = run("taguchi", problem, 10, seed=0, cancel=cancel)
    assert result.reason == "cancelled" and result.history == [] and not result.success


@pytest.mark.parametrize("budget", [0, -5, 2.5, True])
def test_bad_budget_is_rejected(problem, budget) -> None:
    with pytest.raises(InvalidInput, match="budget"):
        run("taguchi", problem, budget, seed=0)


class _BadBounds:
    def __init__(self, lower, upper) -> None:
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)

    def initial_parameters(self) -> np.ndarray:
        return np.zeros(2)

    def bounds(self):
        return self.lower, self.upper

    def rollout(self, params, rng) -> Rollout:
        return Rollout(0.0, False, np.zeros((1, 2)))


@pytest.mark.parametrize(
    "lower, upper",
    [([0.0, 0.0], [1.0, 0.0]), ([1.0, 0.0], [0.0, 1.0]), ([0.0, 0.0], [1.0, np.inf]), ([0.0], [1.0])],
)
def test_bounds_need_min_below_max(lower, upper) -> None:
    with pytest.raises(InvalidInput, match="bounds"):
        run("cmaes", _BadBounds(lower, upper), 10, seed=0)


def test_unknown_method_setting_and_seed_are_rejected(problem) -> None:
    with pytest.raises(InvalidInput, match="method"):
        run("pso", problem, 10, seed=0)
    with pytest.raises(InvalidInput, match="accepted"):
        run("taguchi", problem, 10, seed=0, learning_rate=0.1)
    with pytest.raises(InvalidInput, match="seed"):
        run("taguchi", problem, 10, seed=-1)


def test_start_or_goal_inside_an_obstacle_is_rejected() -> None:
    with pytest.raises(InvalidInput, match="start"):
        toy_reaching_problem(start=(0.5, 0.05))
    with pytest.raises(InvalidInput, match="goal"):
        toy_reaching_problem(goal=(0.52, 0.0))


def test_rewards_stay_finite_far_outside_the_demonstrations(problem) -> None:
    for corner in problem.bounds():
        rollout = problem.rollout(corner, np.random.default_rng(0))
        assert np.isfinite(rollout.reward) and np.all(np.isfinite(rollout.trajectory))


def test_joint_limits_bound_every_rollout() -> None:
    base = toy_reaching_problem(obstacle=None)
    lower, upper = np.array([-0.05, -0.05]), np.array([1.05, 0.05])
    limited = dataclasses.replace(base, limits=(lower, upper))
    params = base.initial_parameters() + np.tile([0.0, 1.0], base.policy.n_parameters // 2)  # push upwards
    rng = np.random.default_rng(0)
    free, bounded = base.rollout(params, rng), limited.rollout(params, rng)
    assert free.trajectory[:, 1].max() > 0.1
    assert np.all(bounded.trajectory >= lower) and np.all(bounded.trajectory <= upper)


def test_a_policy_from_a_fitted_gmm_reproduces_gmr() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, 50)
    demos = [
        np.column_stack([np.sin(np.pi * t), np.cos(np.pi * t)]) + 0.01 * rng.normal(size=(50, 2))
        for _ in range(4)
    ]
    gmm = GMM(n_components=4, n_init=1).fit_demonstrations(t, demos)
    result = gmr(gmm, t, [0], [1, 2])
    policy = GMRPolicy.from_gmr(result, gmm.means_[:, 1:])
    np.testing.assert_allclose(policy.profile(policy.means0.ravel()), result.mean)
    shifted = gmm.means_.copy()
    shifted[:, 1:] += rng.normal(size=(4, 2))
    moved = gmr(GMM.from_parameters(gmm.priors_, shifted, gmm.covariances_), t, [0], [1, 2]).mean
    np.testing.assert_allclose(
        policy.profile(shifted[:, 1:].ravel()), moved, atol=1e-9
    )  # d xi^/d mu_k = h_k I
