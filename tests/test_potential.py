"""Potential-field modulation: DS to the goal, moving attractor, Gaussian repulsors (thesis 5.1-5.5)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, Repulsor, integrate
from studio.learn.potential import PotentialFieldDS, repulsor_acceleration, two_frame_trajectory


def _straight(start: np.ndarray, goal: np.ndarray, n: int = 100) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)[:, None]
    return start + (3 * s**2 - 2 * s**3) * (goal - start)


def test_repulsor_points_away_from_the_centre_with_the_gaussian_magnitude() -> None:
    repulsor = Repulsor(np.array([0.0, 0.0, 0.0]), 0.04 * np.eye(3), amplitude=2.0)
    position = np.array([0.1, 0.2, -0.1])
    a = repulsor_acceleration(position, np.zeros(3), repulsor)
    expected = 2.0 * np.exp(-0.5 * position @ position / 0.04) / np.sqrt((2 * np.pi) ** 3 * 0.04**3)
    assert np.linalg.norm(a) == pytest.approx(expected)
    np.testing.assert_allclose(a / np.linalg.norm(a), position / np.linalg.norm(position))


def test_tangential_component_is_orthogonal_to_the_push() -> None:
    plain = Repulsor(np.zeros(2), 0.01 * np.eye(2), amplitude=1.0)
    tangential = Repulsor(np.zeros(2), 0.01 * np.eye(2), amplitude=1.0, tangential=0.5)
    position, velocity = np.array([-0.1, 0.0]), np.array([1.0, 0.0])  # head-on
    extra = repulsor_acceleration(position, velocity, tangential) - repulsor_acceleration(
        position, velocity, plain
    )
    assert abs(extra @ position) < 1e-12
    assert np.linalg.norm(extra) == pytest.approx(
        0.5 * np.linalg.norm(repulsor_acceleration(position, velocity, plain))
    )


@pytest.mark.parametrize("dim", [2, 3])
def test_the_repulsor_pushes_the_trajectory_around_the_obstacle(dim: int) -> None:
    start, goal = np.zeros(dim), np.eye(dim)[0]
    centre = 0.5 * goal + 0.02 * np.eye(dim)[1]  # slightly off the straight path
    ds = PotentialFieldDS(_straight(start, goal))
    obstacle = Repulsor(centre, 0.01 * np.eye(dim), amplitude=40.0)
    free = integrate(ds, ds.initial_state(start), Context(goal), 400)
    avoided = integrate(ds, ds.initial_state(start), Context(goal, [obstacle]), 400)

    def clearance(p: np.ndarray) -> float:
        return float(np.linalg.norm(p - centre, axis=1).min())

    assert clearance(free.position) < 0.03
    assert clearance(avoided.position) > 0.1
    assert np.linalg.norm(avoided.position[-1] - goal) < 5e-3


def test_any_number_of_obstacles_add_up() -> None:
    ds = PotentialFieldDS(_straight(np.zeros(2), np.ones(2)))
    obstacles = [
        Repulsor(np.array([0.3, 0.3]), 0.02 * np.eye(2), 5.0),
        Repulsor(np.array([0.7, 0.6]), 0.02 * np.eye(2), 5.0),
    ]
    state = ds.initial_state(np.array([0.5, 0.4]))
    context = Context(np.ones(2))
    total = ds.acceleration(state, Context(np.ones(2), obstacles)) - ds.acceleration(state, context)
    parts = sum(repulsor_acceleration(state.position, state.velocity, r) for r in obstacles)
    np.testing.assert_allclose(total, ds.weights[2] * parts)


def test_the_attractor_stops_on_its_last_point_after_T() -> None:
    attractor = _straight(np.zeros(2), np.array([0.5, 0.5]), 50)
    ds = PotentialFieldDS(attractor, weights=(0.0, 1.0, 0.0))
    trajectory = integrate(ds, ds.initial_state(np.zeros(2)), Context(np.array([9.0, 9.0])), 600)
    np.testing.assert_allclose(trajectory.position[-1], attractor[-1], atol=1e-3)


def test_a_moving_obstacle_changes_the_motion_at_once() -> None:
    ds = PotentialFieldDS(_straight(np.zeros(2), np.array([1.0, 0.0])))
    context = Context(np.array([1.0, 0.0]), [])
    state = ds.initial_state(np.array([0.4, 0.01]))
    before = ds.step(state, context)
    context.obstacles.append(Repulsor(np.array([0.45, 0.0]), 0.01 * np.eye(2), 10.0))
    after = ds.step(state, context)
    assert after.velocity[0] < before.velocity[0] - 1e-3


def test_two_frame_product_starts_at_the_start_and_ends_at_the_goal() -> None:
    n, start, goal = 50, np.array([0.2, -0.1]), np.array([1.0, 0.4])
    s = np.linspace(0.0, 1.0, n)
    # Frame 1 (start): precise at the beginning; frame 2 (goal): precise at the end.
    mean_start = np.outer(s, goal - start + np.array([0.3, 0.0]))  # learned displacement, slightly off
    mean_goal = np.outer(s - 1.0, goal - start)
    cov_start = (1e-4 + s[:, None, None] ** 2) * np.eye(2)
    cov_goal = (1e-4 + (1.0 - s)[:, None, None] ** 2) * np.eye(2)
    mean, cov = two_frame_trajectory([mean_start, mean_goal], [cov_start, cov_goal], [start, goal])
    assert mean.shape == (n, 2) and cov.shape == (n, 2, 2)
    np.testing.assert_allclose(mean[0], start, atol=1e-3)
    np.testing.assert_allclose(mean[-1], goal, atol=1e-3)
    # Equal covariances in the middle: the mean is the average of the two frames' predictions.
    k = n // 2
    w1, w2 = np.linalg.inv(cov_start[k]), np.linalg.inv(cov_goal[k])
    expected = np.linalg.solve(w1 + w2, w1 @ (mean_start[k] + start) + w2 @ (mean_goal[k] + goal))
    np.testing.assert_allclose(mean[k], expected)


def test_bad_weights_are_rejected() -> None:
    with pytest.raises(InvalidInput, match="weights"):
        PotentialFieldDS(np.zeros((10, 2)), weights=(0.5, 0.5, 0.5))
    with pytest.raises(InvalidInput, match="frames"):
        two_frame_trajectory([], [], [])
