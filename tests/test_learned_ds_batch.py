"""The learned DS's rollouts of a population, stepped together, equal its rollouts one by one bit for bit."""

import numpy as np
import pytest

from studio.lab.ch5_jobs import vite_demonstrations
from studio.learn.dynamics import Repulsor
from studio.learn.gmm import GMM
from studio.learn.improve.base import BatchProblem
from studio.learn.improve.problems import LearnedDSProblem
from studio.learn.learned_ds import LearnedDS


@pytest.mark.parametrize("attract", [0.0, 4.0])
def test_a_batch_of_centres_equals_its_rollouts_one_by_one(attract: float) -> None:
    rng = np.random.default_rng(3)
    reference = np.array([0.0, -0.15, 0.12])
    gmm = GMM(n_components=5, n_init=1, time_column=None, random_state=3)
    learned = LearnedDS(gmm.fit(np.concatenate(vite_demonstrations(reference, 6, rng))), attract=attract)
    start = reference + 0.01
    obstacle = Repulsor(0.5 * start, np.eye(3), 0.0, radius=0.02)
    problem = LearnedDSProblem(learned, start, np.zeros(3), [obstacle], n_steps=300, tolerance=0.02)
    assert isinstance(problem, BatchProblem)  # Taguchi's rows go through rollout_batch
    lower, upper = problem.bounds()
    params = lower + (upper - lower) * rng.uniform(size=(12, len(lower)))
    params[0] = problem.initial_parameters()
    batch = problem.rollout_batch(params, rng)
    one_by_one = [problem.rollout(p, rng) for p in params]
    assert {r.info["collided"] for r in one_by_one} == {True, False}  # both kinds of rollout are compared
    for a, b in zip(batch, one_by_one, strict=True):
        assert a.reward == b.reward and a.success == b.success
        assert np.array_equal(a.trajectory, b.trajectory) and a.info["collided"] == b.info["collided"]
        assert np.array_equal(a.info["velocity"], b.info["velocity"])
