"""Rewards 4.13, 4.14-4.15, A.1-A.2, fitness and the success test, on hand-made trajectories."""

import numpy as np
import pytest

from studio.learn.rewards import (
    fitness,
    reward,
    reward_first_version,
    reward_forbidden_volume,
    task_success,
    time_to_goal,
)

T = np.array([0.0, 0.1, 0.2, 0.3])
POSITION = np.array([[0.0, 0.0], [0.3, 0.0], [0.6, 0.4], [0.6, 0.4]])
VELOCITY = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
FIRST = np.array([[0.0, 0.0], [3.0, 0.0]])  # the first trial's profile, 0 after its end
GOAL = np.array([0.6, 0.4])


def test_task_success_is_a_distance_threshold() -> None:
    assert task_success(np.array([0.6, 0.405]), GOAL, 0.01)
    assert not task_success(np.array([0.6, 0.42]), GOAL, 0.01)


def test_time_to_goal_is_the_first_arrival_or_the_duration() -> None:
    assert time_to_goal(T, POSITION, GOAL, 0.01) == pytest.approx(0.2)
    assert time_to_goal(T, POSITION, np.array([5.0, 5.0]), 0.01) == pytest.approx(0.3)


def test_reward_first_version_is_4_13() -> None:
    noisy = np.array([[0.0, 0.0], [3.0, 1.0]])
    value = reward_first_version(noisy, FIRST, np.array([0.6, 0.0]), GOAL, c1=2.0, c2=10.0)
    assert value == pytest.approx(-2.0 * 1.0 - 10.0 * 0.4)


def test_reward_is_4_14_4_15() -> None:
    similarity = 0 + 0 + 5 + 0  # |v - first| per step: first is 0 after its two steps
    smoothness = 3 + 4 + 5  # |v_t - v_t-1|
    value = reward(T, POSITION, VELOCITY, FIRST, GOAL, c=(1.0, 2.0, 3.0, 4.0), tolerance=0.01)
    assert value == pytest.approx(-1.0 * similarity - 2.0 * smoothness - 3.0 * 0.0 - 4.0 * 0.2)


def test_reward_penalises_missing_the_goal() -> None:
    far = POSITION.copy()
    far[-1] = [0.6, 0.0]
    near_value = reward(T, POSITION, VELOCITY, FIRST, GOAL)
    far_value = reward(T, far, VELOCITY, FIRST, GOAL)
    assert far_value == pytest.approx(near_value - 100.0 * 0.4)  # c3 |xi_T - xi^g|; T^g is the same


def test_forbidden_volume_reward_is_a_1_a_2() -> None:
    def inside(p: np.ndarray) -> np.ndarray:  # V: the half-plane y > 0.2
        return p[:, 1] > 0.2

    value = reward_forbidden_volume(POSITION, VELOCITY, FIRST, GOAL, inside, c=(1.0, 10.0, 100.0))
    assert value == pytest.approx(-1.0 * 5.0 + 10.0 * -2 - 0.0)


def test_fitness_is_the_absolute_reward() -> None:
    assert fitness(-12.5) == 12.5
    assert fitness(reward(T, POSITION, VELOCITY, FIRST, GOAL)) > 0
