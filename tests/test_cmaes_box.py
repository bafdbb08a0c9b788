"""CMA-ES on the box task converges as the thesis's Taguchi does: F on the best fitness and a shrunk step."""

import numpy as np
import pytest

from studio.arm.rollout import relearning_problem
from studio.exceptions import InvalidInput
from studio.lab import ch45_jobs
from studio.learn.improve.registry import run
from studio.tasks import box


@pytest.fixture(scope="module")
def problem():
    model = ch45_jobs.box_model(4, 1)
    start = box.start_line("hoap3", "right", 3)[2]
    return relearning_problem("hoap3", "right", box.default_scene("hoap3", "right"), model=model, start=start)


def test_cmaes_converges_before_the_budget_and_repeats(problem) -> None:
    a = run("cmaes", problem, 1500, 4, stop="convergence", range_tolerance=0.05)
    assert a.reason == "converged" and a.trials_to_convergence == len(a.history) < 1500
    b = run("cmaes", problem, 1500, 4, stop="convergence", range_tolerance=0.05)
    assert [t.reward for t in a.history] == [t.reward for t in b.history]
    np.testing.assert_array_equal(a.best_params, b.best_params)
    # pycma's own criteria (range test off) do not stop it within the same budget
    alone = run("cmaes", problem, 1500, 4, stop="convergence", range_tolerance=0.0)
    assert alone.reason == "budget" and alone.trials_to_convergence is None
    assert [t.reward for t in alone.history[: len(a.history)]] == [t.reward for t in a.history]


def test_cmaes_rejects_a_bad_range_tolerance(problem) -> None:
    with pytest.raises(InvalidInput):
        run("cmaes", problem, 10, 4, stop="convergence", range_tolerance=1.5)
