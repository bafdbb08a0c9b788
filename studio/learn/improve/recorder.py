"""The trial recorder of a relearning run and its stopping rules (4.5.5).

The stopping rule is a parameter: "reached" (the first noise-free trial that reaches the goal without
contact), "threshold" (the first noise-free reward above R_t, 4.35) or "convergence" (the method's own test:
4.34, 4.48, pycma's). Whatever the rule, the recorder notes the trials to each of the three, so one run to
convergence gives all of them. A population method opens an :meth:`Recorder.iteration`; a rule that holds
inside it ends the run only when the iteration (all its rows, Taguchi's confirmation run) is done.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.improve.base import (
    STOPS,
    BatchProblem,
    RelearningProblem,
    RelearningResult,
    Rollout,
    Trial,
)


class StopRelearning(Exception):
    """Raised inside a method by the :class:`Recorder` to end the run; carries the reason."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def check_bounds(lower: np.ndarray, upper: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the bounds as float arrays of shape (size,), or raise :class:`InvalidInput`."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if lower.shape != (size,) or upper.shape != (size,):
        raise InvalidInput(
            f"bounds must have shape ({size},), got {lower.shape} and {upper.shape}", field="bounds"
        )
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower < upper)):
        bad = np.flatnonzero(~(lower < upper))
        raise InvalidInput(
            f"bounds need finite min < max for every parameter; fails at {bad.tolist()}", field="bounds"
        )
    return lower, upper


def check_stop(stop: str, threshold: float | None) -> None:
    """Raise :class:`InvalidInput` unless ``stop`` is one of :data:`STOPS` and R_t is finite (needed by
    "threshold")."""
    if stop not in STOPS:
        raise InvalidInput(f"stop must be one of {STOPS}, got {stop!r}", field="stop")
    if threshold is None:
        if stop == "threshold":
            raise InvalidInput("stop 'threshold' needs a threshold R_t (4.35)", field="threshold")
    elif isinstance(threshold, bool) or not np.isfinite(threshold):
        raise InvalidInput(f"threshold must be a finite reward, got {threshold!r}", field="threshold")


class Recorder:
    """Runs the rollouts of a method, records them as trials and ends the run when a stopping rule holds.

    The rule ``stop`` (:data:`STOPS`) is tested after each noise-free trial, at once outside an
    :meth:`iteration` and at its end inside one; "convergence" is the method's return. The budget ends the
    run after any trial, ``cancel`` before any trial.
    """

    def __init__(
        self,
        problem: RelearningProblem,
        budget: int,
        rng: np.random.Generator,
        *,
        on_trial: Callable[[Trial], None] | None = None,
        cancel: threading.Event | None = None,
        stop: str = "reached",
        threshold: float | None = None,
    ) -> None:
        check_stop(stop, threshold)
        self.problem = problem
        self._batched = isinstance(problem, BatchProblem)  # the protocol check is slow: once
        self.budget = budget
        self.rng = rng
        self.on_trial = on_trial
        self.cancel = cancel
        self.stop = stop
        self.threshold = threshold
        self.history: list[Trial] = []
        self.lower, self.upper = check_bounds(*problem.bounds(), len(problem.initial_parameters()))
        self.trials_to_reached: int | None = None
        self.trials_to_threshold: int | None = None
        self.trials_to_convergence: int | None = None
        self._pending: str | None = None
        self._depth = 0

    @property
    def remaining(self) -> int:
        """Rollouts left in the budget."""
        return self.budget - len(self.history)

    def _check_cancel(self) -> None:
        if self.cancel is not None and self.cancel.is_set():
            raise StopRelearning("cancelled")

    def _record(self, rollout: Rollout, params: np.ndarray, exploratory: bool) -> None:
        reward = float(rollout.reward)
        if not np.isfinite(reward):
            raise InvalidInput(f"a rollout returned a non-finite reward {reward!r}", field="reward")
        trial = Trial(
            len(self.history), reward, bool(rollout.success), rollout.trajectory, params.copy(), exploratory
        )
        self.history.append(trial)
        if self.on_trial is not None:
            self.on_trial(trial)
        if not exploratory:
            count = len(self.history)
            if trial.success and self.trials_to_reached is None:
                self.trials_to_reached = count
                if self.stop == "reached":
                    self._pending = "success"
            above = self.threshold is not None and reward > self.threshold
            if above and self.trials_to_threshold is None:
                self.trials_to_threshold = count
                if self.stop == "threshold":
                    self._pending = "reward threshold"
            if self._pending is not None and self._depth == 0:
                raise StopRelearning(self._pending)
        if self.remaining <= 0:
            raise StopRelearning("budget")

    @contextmanager
    def iteration(self) -> Iterator[None]:
        """One iteration of a population method (Taguchi's rows and confirmation, a CMA-ES generation): a
        stopping rule that holds inside it ends the run when it is complete (budget and cancel still end it
        at once)."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if self._pending is not None and self._depth == 0:
            raise StopRelearning(self._pending)

    def converged(self) -> str:
        """Note that the method's convergence test held after the trials so far; returns "converged"."""
        if self.trials_to_convergence is None:
            self.trials_to_convergence = len(self.history)
        return "converged"

    def evaluate(self, params: np.ndarray) -> Rollout:
        """One noise-free rollout, recorded as a trial."""
        self._check_cancel()
        params = np.asarray(params, dtype=float)
        rollout = self.problem.rollout(params, self.rng)
        self._record(rollout, params, exploratory=False)
        return rollout

    def evaluate_batch(self, params: np.ndarray) -> list[Rollout]:
        """Noise-free rollouts of the rows of ``params`` (N, P), batched when the problem offers
        ``rollout_batch``; the trials are recorded in row order, as if run one by one, up to the budget, and
        the stopping rules and ``cancel`` are checked between them."""
        self._check_cancel()
        params = np.asarray(params, dtype=float)[: self.remaining]
        if self._batched:
            rollouts = self.problem.rollout_batch(params, self.rng)
        else:
            rollouts = [self.problem.rollout(row, self.rng) for row in params]
        for i, (rollout, row) in enumerate(zip(rollouts, params, strict=True)):
            if i:
                self._check_cancel()
            self._record(rollout, row, exploratory=False)
        return rollouts

    def explore(self, params: np.ndarray, sample: Callable[[], tuple[Rollout, np.ndarray]]) -> np.ndarray:
        """Run ``sample()`` (a noisy rollout and its psi), record it as an exploratory trial, return psi."""
        self._check_cancel()
        rollout, psi = sample()
        self._record(rollout, np.asarray(params, dtype=float), exploratory=True)
        return psi

    def result(self, reason: str, seed: int, method: str) -> RelearningResult:
        """The result: best noise-free trial, preferring successful ones, then higher reward."""
        counts = (self.stop, self.threshold, self.trials_to_reached, self.trials_to_threshold,
                  self.trials_to_convergence)  # fmt: skip
        candidates = [t for t in self.history if not t.exploratory]
        if not candidates:  # cancelled before the first trial
            initial = np.asarray(self.problem.initial_parameters(), dtype=float)
            return RelearningResult(self.history, initial, -np.inf, False, reason, seed, method, *counts)
        best = max(candidates, key=lambda t: (t.success, t.reward))
        return RelearningResult(
            self.history, best.params.copy(), best.reward, best.success, reason, seed, method, *counts
        )
