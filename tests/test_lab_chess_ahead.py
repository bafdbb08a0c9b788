"""The chess problem rolls eNAC's episodes ahead (explore_ahead) with the same results as without."""

import numpy as np
import pytest

from studio.arm.rollout import relearning_problem
from studio.lab import ch45_jobs
from studio.lab.ch45_problems import ForbiddenVolumeProblem
from studio.lab.settings import THESIS
from studio.learn.improve.base import RewindableExploringProblem
from studio.learn.improve.registry import run
from studio.tasks import chess


class _NoAhead:
    """The chess problem with explore_batch but without explore_ahead (the lab's wrapper before)."""

    def __init__(self, inner: ForbiddenVolumeProblem) -> None:
        self.inner = inner

    def initial_parameters(self):
        return self.inner.initial_parameters()

    def bounds(self):
        return self.inner.bounds()

    def rollout(self, params, rng):
        return self.inner.rollout(params, rng)

    def rollout_batch(self, params, rng):
        return self.inner.rollout_batch(params, rng)

    def explore(self, params, rng):
        return self.inner.explore(params, rng)

    def explore_batch(self, params, count, rng):
        return self.inner.explore_batch(params, count, rng)


def test_chess_episodes_rolled_ahead_equal_those_rolled_in_batches() -> None:
    scene = chess.default_scene("hoap3", "right")
    model = ch45_jobs.chess_model(4, 1)
    start = chess.start_line("hoap3", "right", 23)[0]
    inner = relearning_problem("hoap3", "right", scene, model=model, start=start, goal="piece", tau=35.0)
    problem = ForbiddenVolumeProblem(inner, scene)
    assert isinstance(problem, RewindableExploringProblem)
    assert not isinstance(_NoAhead(problem), RewindableExploringProblem)
    settings = {**THESIS.nac, "max_episodes": 15}  # forced updates, so episodes rolled ahead are rewound
    ahead = run("nac", problem, 120, 5, stop="convergence", **settings)
    batched = run("nac", _NoAhead(problem), 120, 5, stop="convergence", **settings)
    assert len(ahead.history) == len(batched.history) == 120
    assert sum(not t.exploratory for t in ahead.history) > 3
    for a, b in zip(ahead.history, batched.history, strict=True):
        assert a.exploratory == b.exploratory
        np.testing.assert_array_equal(a.params, b.params)  # the same draws and updates, bit for bit
        assert a.reward == pytest.approx(b.reward, abs=1e-9)  # reward_batch sums in another order
