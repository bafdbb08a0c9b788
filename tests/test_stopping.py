"""The stopping rules of a relearning run (4.5.5): "reached", "threshold" (4.35), "convergence" (4.34, 4.48),
their trial counts, and whole iterations for the population methods."""

import dataclasses

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.improve.orthogonal import orthogonal_array, smallest_array
from studio.learn.improve.policy import toy_reaching_problem
from studio.learn.improve.registry import run

R_T = -10.0


@pytest.fixture(scope="module")
def problem():
    return toy_reaching_problem()


def _rows(problem) -> int:
    return len(orthogonal_array(smallest_array(len(problem.initial_parameters()))))


def test_reached_may_stop_in_the_first_iteration_but_only_at_its_end(problem) -> None:
    result = run("taguchi", problem, 2000, seed=1, stop="reached", threshold=R_T)
    assert result.reason == "success" and result.trials_to_reached is not None
    assert result.trials_to_reached < len(result.history) == 1 + _rows(problem) + 1  # the whole iteration
    assert result.trials_to_threshold is None and result.trials_to_convergence is None
    assert result.best_reward < R_T  # reached, but far from R_t: the mid-range rows fling the point clear


def test_threshold_runs_whole_iterations_until_r_t(problem) -> None:
    result = run("taguchi", problem, 2000, seed=1, stop="threshold", threshold=R_T)
    assert result.reason == "reward threshold" and result.best_reward > R_T
    assert (len(result.history) - 1) % (_rows(problem) + 1) == 0
    assert result.trials_to_reached < result.trials_to_threshold <= len(result.history)
    above = [t.index + 1 for t in result.history if not t.exploratory and t.reward > R_T]
    assert above[0] == result.trials_to_threshold


def test_convergence_counts_all_three(problem) -> None:
    result = run("taguchi", problem, 3000, seed=1, stop="convergence", threshold=R_T)
    assert result.reason == "converged" and result.trials_to_convergence == len(result.history)
    assert result.trials_to_reached < result.trials_to_threshold < result.trials_to_convergence
    assert result.stop == "convergence" and result.threshold == R_T


def test_cmaes_ends_after_a_whole_generation(problem) -> None:
    popsize = 7
    result = run("cmaes", problem, 2000, seed=1, stop="threshold", threshold=R_T, popsize=popsize)
    assert result.reason == "reward threshold"
    assert (len(result.history) - 1) % popsize == 0


def test_the_threshold_defaults_to_the_problems_r_t(problem) -> None:
    @dataclasses.dataclass(frozen=True)
    class WithThreshold:
        inner: object
        reward_threshold: float = R_T

        def __getattr__(self, name):
            return getattr(self.inner, name)

    wrapped = WithThreshold(problem)
    result = run("taguchi", wrapped, 2000, seed=1, stop="threshold")
    assert result.threshold == R_T and result.reason == "reward threshold"


def test_bad_stops_are_rejected_by_field(problem) -> None:
    with pytest.raises(InvalidInput) as error:
        run("taguchi", problem, 10, seed=0, stop="forever")
    assert error.value.field == "stop"
    with pytest.raises(InvalidInput) as error:
        run("taguchi", problem, 10, seed=0, stop="threshold")
    assert error.value.field == "threshold"
    with pytest.raises(InvalidInput) as error:
        run("taguchi", problem, 10, seed=0, stop="threshold", threshold=float("nan"))
    assert error.value.field == "threshold"


def test_the_older_spelling_maps_onto_the_rules(problem) -> None:
    assert run("taguchi", problem, 60, seed=0, stop_on_success=False).stop == "convergence"
    assert (
        run("taguchi", problem, 60, seed=0, stop_on_success=False, reward_threshold=R_T).stop == "threshold"
    )
    assert run("taguchi", problem, 60, seed=0).stop == "reached"


def test_taguchi_convergence_needs_the_range_to_shrink(problem) -> None:
    rows = _rows(problem) + 1
    early = run("taguchi", problem, 5000, seed=0, stop="convergence", range_tolerance=1.0)
    full = run("taguchi", problem, 5000, seed=0, stop="convergence", range_tolerance=1e-3)
    assert early.reason == full.reason == "converged"
    iterations = (len(full.history) - 1) // rows
    assert iterations >= int(np.ceil(np.log(1e-3) / np.log(0.8))) + 1  # R_q / R_1 = 0.8^(q-1) < 1e-3
    assert len(early.history) < len(full.history)
    assert full.best_reward >= early.best_reward
