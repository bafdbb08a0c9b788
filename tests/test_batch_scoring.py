"""Scoring a batch as arrays gives what scoring each rollout alone gives (to 1e-12): the reward
(4.14-4.15), the success test and the reasons of :class:`ArmReachingProblem`'s kinematic rollouts."""

import numpy as np
import pytest

from studio.arm.ds_model import fit_ds_model
from studio.arm.path import roll
from studio.arm.reaching import _reached_batch, score_batch
from studio.arm.rollout import relearning_problem
from studio.arm.setup import reached
from studio.learn.dynamics import Context, ModulatedDS
from studio.learn.improve.policy import GMRPolicy
from studio.learn.rewards import reward, reward_batch
from studio.tasks.box import default_scene, demonstrate

ROBOT, ARM = "hoap3", "right"


@pytest.fixture(scope="module")
def model():
    return fit_ds_model(demonstrate(ROBOT, ARM, count=6, seed=1))


def test_reward_batch_equals_the_reward_of_each_trajectory() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(120) * 0.01
    goal = np.array([0.3, -0.2, 0.1])
    position = (
        goal + np.cumsum(rng.normal(0, 0.01, (120, 9, 3)), axis=0) * np.linspace(1, 0, 120)[:, None, None]
    )
    position[:, 0] += 1.0  # never within the tolerance: T^g is the duration
    velocity = rng.normal(0, 0.1, (120, 9, 3))
    for first in (rng.normal(0, 0.1, (80, 3)), rng.normal(0, 0.1, (150, 3))):  # shorter and longer
        batch = reward_batch(t, position, velocity, first, goal, c=(0.1, 1.0, 100.0, 1.0), tolerance=0.02)
        single = [reward(t, position[:, i], velocity[:, i], first, goal, tolerance=0.02) for i in range(9)]
        np.testing.assert_allclose(batch, single, rtol=0, atol=1e-12)


@pytest.mark.parametrize("space", ["joint", "cartesian"])
def test_a_scored_batch_equals_each_rollout_scored_alone(model, space: str) -> None:
    problem = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), model=model, space=space)
    low, high = problem.bounds()
    rows = np.random.default_rng(0).uniform(low, high, (24, len(low)))
    rows[0] = problem.initial_parameters()
    s = problem.setup
    limits = (s.arm.lower, s.arm.upper) if space == "joint" else (None, None)
    ds = ModulatedDS(
        problem.policy.profile(rows), s.model.dt, tau=problem.tau, lower=limits[0], upper=limits[1]
    )
    path = roll(
        ds, ds.initial_state(np.tile(problem.start, (24, 1))), Context(problem.goal.copy()), problem.n_steps,
        s.arm, s.collision, joints0=np.tile(s.start_joints, (24, 1)), cartesian=space == "cartesian",
    )  # fmt: skip
    batch = score_batch(path, problem.policy.profile0, problem.goal, s, problem.weights, problem.tolerance)
    alone = [problem.score_path(path, i) for i in range(24)]
    served = problem.rollout_batch(rows, np.random.default_rng(0))
    for b, a, r in zip(batch, alone, served, strict=True):
        assert abs(b.reward - a.reward) <= 1e-12 and abs(r.reward - a.reward) <= 1e-12
        assert b.success == a.success == r.success
        assert b.info["reason"] == a.info["reason"] and b.info["contact"] == a.info["contact"]
        assert b.info["collided"] == a.info["collided"]
        assert abs(b.info["distance"] - a.info["distance"]) <= 1e-12
        np.testing.assert_array_equal(b.trajectory, a.trajectory)
        np.testing.assert_array_equal(b.info["joint_angles"], a.info["joint_angles"])
    outcomes = {(a.success, a.info["collided"]) for a in alone}
    assert (True, False) in outcomes and (False, True) in outcomes  # reaches and contacts both compared


def test_the_batched_success_test_equals_reached(model) -> None:
    problem = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), model=model)
    s = problem.setup
    box = s.target
    ends = box.position + np.random.default_rng(5).uniform(-1.5, 1.5, (4000, 3)) * box.half_size
    ends[:, 2] += box.half_size[2] + 0.04 * np.random.default_rng(6).random(4000)
    distances = np.linalg.norm(ends - s.goal_point, axis=1)
    batch = _reached_batch(ends, distances, s)
    alone = [reached(end, s.goal_point, box) for end in ends]
    assert batch.tolist() == alone and 0 < sum(alone) < len(alone)


def test_the_profiles_of_a_population_equal_the_sum_over_components() -> None:
    rng = np.random.default_rng(4)
    responsibilities, means0, profile0 = (
        rng.random((300, 5)),
        rng.normal(size=(5, 4)),
        rng.normal(size=(300, 4)),
    )
    policy = GMRPolicy(profile0, responsibilities, means0, np.tile(np.eye(4), (300, 1, 1)))
    params = rng.normal(size=(55, 20))
    shift = params.reshape(55, 5, 4) - means0
    expected = profile0[:, None, :] + (responsibilities[:, None, :, None] * shift[None]).sum(axis=2)  # (4.12)
    np.testing.assert_allclose(policy.profile(params), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(policy.profile(params[7]), expected[:, 7], rtol=0, atol=1e-12)
