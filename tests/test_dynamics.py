"""VITE-like DS, gamma(t), the joint-limit factor L and step-by-step integration (thesis 4.1-4.11)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, ModulatedDS, integrate, vite_acceleration
from studio.learn.modulation import gamma_v1, gamma_v2, gamma_v2_step, joint_limit_factor


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_unmodulated_ds_reaches_the_goal_from_20_random_starts(dim: int) -> None:
    rng = np.random.default_rng(3)
    goal = rng.uniform(-0.5, 0.5, dim)
    ds = ModulatedDS()
    for start in rng.uniform(-1.0, 1.0, (20, dim)):
        trajectory = integrate(ds, ds.initial_state(start), Context(goal), 400)
        assert np.linalg.norm(trajectory.position[-1] - goal) < 1e-3


def test_vite_acceleration_is_4_1() -> None:
    a = vite_acceleration(np.array([1.0, 0.0]), np.array([0.5, 0.0]), np.zeros(2), 10.0, 2.5)
    np.testing.assert_allclose(a, [10.0 * (-0.5 - 2.5), 0.0])


def test_euler_step_uses_dt() -> None:
    ds = ModulatedDS(dt=0.02)
    state = ds.step(ds.initial_state(np.array([1.0])), Context(np.zeros(1)))
    expected_velocity = 0.02 * 10.0 * 2.5 * -1.0  # xi. = xi.^r + dt xi.. (4.2 erratum)
    np.testing.assert_allclose(state.velocity, [expected_velocity])
    np.testing.assert_allclose(state.position, [1.0 + 0.02 * expected_velocity])
    assert state.t == pytest.approx(0.02)


def test_gamma_v1_is_4_4() -> None:
    np.testing.assert_allclose(
        gamma_v1(np.array([0.0, 25.0, 50.0, 100.0, 150.0]), 100.0), [1, 0.5625, 0.25, 0, 0]
    )


@pytest.mark.parametrize("n_steps", [50, 100, 300])
def test_gamma_v2_with_tau_35_is_below_1e_3_at_T(n_steps: int) -> None:
    profile = gamma_v2(n_steps, 35.0)
    assert profile[0] == 1.0
    assert profile[-1] < 1e-3
    assert np.all((profile >= 0.0) & (profile <= 1.0))


def test_gamma_v2_decays_faster_with_larger_tau() -> None:
    slow, fast = gamma_v2(100, 35.0), gamma_v2(100, 170.0)
    assert fast[20] < slow[20]
    assert np.argmax(fast == 0.0) < np.argmax(slow == 0.0)


def test_gamma_v2_stays_at_zero() -> None:
    assert gamma_v2_step(0.0, -0.3, 35.0, 0.01) == (0.0, 0.0)


@pytest.mark.parametrize("tau", [34.9, 0.0, 170.1, 1000.0])
def test_tau_outside_35_170_is_rejected(tau: float) -> None:
    with pytest.raises(InvalidInput, match=r"tau must be in \[35, 170\]"):
        gamma_v2(100, tau)
    with pytest.raises(InvalidInput, match="tau"):
        ModulatedDS(tau=tau)


def test_bad_settings_are_rejected() -> None:
    with pytest.raises(InvalidInput, match="gamma"):
        ModulatedDS(gamma="v3")
    with pytest.raises(InvalidInput, match="dt"):
        ModulatedDS(dt=0.0)
    with pytest.raises(InvalidInput, match="n_steps"):
        ds = ModulatedDS()
        integrate(ds, ds.initial_state(np.zeros(2)), Context(np.ones(2)), 0)


def test_joint_limit_factor_is_1_at_mid_range_and_0_outside() -> None:
    lower, upper = np.array([-1.0, 0.0, -2.0]), np.array([1.0, 2.0, 0.0])
    np.testing.assert_allclose(joint_limit_factor(0.5 * (lower + upper), lower, upper), 1.0)
    np.testing.assert_array_equal(joint_limit_factor(lower - 1e-6, lower, upper), 0.0)
    np.testing.assert_array_equal(joint_limit_factor(upper + 0.1, lower, upper), 0.0)
    at_limit = joint_limit_factor(upper, lower, upper)
    assert np.all((at_limit > 0.0) & (at_limit < 0.05))  # 1 - arctanh(0.76)^10 = 0.04
    inside = joint_limit_factor(lower + 0.25 * (upper - lower), lower, upper)
    assert np.all((inside > 0.99) & (inside < 1.0))


def test_joint_limits_keep_the_ds_inside() -> None:
    lower, upper = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    ds = ModulatedDS(lower=lower, upper=upper)
    trajectory = integrate(ds, ds.initial_state(np.zeros(2)), Context(np.array([3.0, -0.5])), 500)
    assert np.all(trajectory.position <= upper) and np.all(trajectory.position >= lower)
    assert trajectory.position[-1, 0] > 0.9
    assert trajectory.position[-1, 1] == pytest.approx(-0.5, abs=1e-3)


def test_modulation_shapes_the_path_and_the_ds_still_converges() -> None:
    goal = np.array([1.0, 0.0])
    modulation = np.tile([0.0, 1.0], (100, 1))  # demonstrated: upwards first
    for gamma in ("v1", "v2"):
        ds = ModulatedDS(modulation, gamma=gamma)
        trajectory = integrate(ds, ds.initial_state(np.zeros(2)), Context(goal), 400)
        assert trajectory.position[:100, 1].max() > 0.1
        assert np.linalg.norm(trajectory.position[-1] - goal) < 1e-3
        assert np.all(trajectory.gamma[101:] == 0.0)  # past T the DS runs alone


def test_a_moving_goal_changes_the_motion_at_once() -> None:
    ds = ModulatedDS(np.tile([0.5, 0.0], (100, 1)))
    start = ds.initial_state(np.zeros(2))
    fixed = integrate(ds, start, Context(np.array([1.0, 0.0])), 120)

    def move_goal(state: DSState, context: Context) -> None:
        if state.t >= 0.5 - 1e-9:
            context.goal = np.array([1.0, 1.0])

    moved = integrate(ds, start, Context(np.array([1.0, 0.0])), 120, before_step=move_goal)
    np.testing.assert_array_equal(moved.position[:51], fixed.position[:51])
    assert moved.velocity[51, 1] > fixed.velocity[51, 1] + 1e-3  # the step right after the move


def test_batched_integration_equals_one_by_one() -> None:
    rng = np.random.default_rng(0)
    modulation = rng.normal(size=(50, 3, 2))
    goal = np.array([1.0, 0.5])
    ds = ModulatedDS(modulation)
    starts = rng.normal(size=(3, 2))
    batch = integrate(ds, ds.initial_state(starts), Context(goal), 80)
    for i in range(3):
        single_ds = ModulatedDS(modulation[:, i])
        single = integrate(single_ds, single_ds.initial_state(starts[i]), Context(goal), 80)
        np.testing.assert_allclose(batch.position[:, i], single.position, atol=1e-12)


def test_a_blocked_system_stops_where_it_is() -> None:
    ds = ModulatedDS()
    wall = 0.3

    def blocked(position: np.ndarray) -> np.ndarray:
        return position[..., 0] > wall

    trajectory = integrate(
        ds, ds.initial_state(np.zeros(2)), Context(np.array([1.0, 0.0])), 200, blocked=blocked
    )
    assert bool(trajectory.blocked)
    assert trajectory.position[:, 0].max() <= wall
    np.testing.assert_array_equal(trajectory.position[-1], trajectory.position[-50])
    np.testing.assert_array_equal(trajectory.velocity[-1], 0.0)
