"""One interface for every relearning method (thesis 4.5, 4.7; CMA-ES as a modern baseline).

A :class:`RelearningProblem` bundles what a rollout needs (arm or point, scene, start, goal, model, reward)
and exposes only parameters, their bounds and rollouts. :func:`~studio.learn.improve.registry.run` dispatches
to a
method, counts every rollout as a trial, calls ``on_trial`` after each, checks ``cancel`` between trials and
returns the history
and the best parameters. The first trial always uses the unmodified parameters, so no learning happens when
the plain DS already succeeds (4.5.5).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from studio.exceptions import InvalidInput


@dataclass(frozen=True)
class Rollout:
    """Outcome of one rollout: reward r_q (<= 0, higher is better), task success, trajectory (T, d)."""

    reward: float
    success: bool
    trajectory: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class RelearningProblem(Protocol):
    """What every relearning method needs.

    ``rollout`` must be deterministic given ``params`` and the state of ``rng``, and must never return a
    non-finite reward (a failed rollout is a low reward with ``success=False``).

    Notes
    -----
    A GMR-modulated reaching problem (chapter 4) takes its parameters from
    :class:`~studio.learn.improve.policy.GMRPolicy` (``means0.ravel()``), its bounds from
    :func:`~studio.learn.improve.taguchi.speed_limit_bounds`, turns ``params`` into a profile with
    ``policy.profile(params)`` (or a noisy one and psi with ``policy.sample`` for ``explore``), integrates
    :class:`~studio.learn.dynamics.ModulatedDS` and scores the played trajectory with
    :func:`~studio.learn.improve.policy.score_rollout`.
    :class:`~studio.learn.improve.policy.ModulatedDSProblem` is the kinematic version with spherical
    obstacles.
    """

    def initial_parameters(self) -> np.ndarray:
        """The unmodified parameters (P,), e.g. the GMM output means flattened."""
        ...

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (P,) each, in the parameters' units; lower < upper."""
        ...

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        """Run the reproduction with ``params`` (P,) and score it."""
        ...


@runtime_checkable
class ExploringProblem(RelearningProblem, Protocol):
    """A problem that explores in action space for eNAC (4.12): a noisy rollout and its score function."""

    def explore(self, params: np.ndarray, rng: np.random.Generator) -> tuple[Rollout, np.ndarray]:
        """A rollout with exploration noise and psi (P,) = sum_t grad_params log pi (u_t)."""
        ...


@runtime_checkable
class BatchProblem(RelearningProblem, Protocol):
    """A problem that evaluates a population at once (Taguchi's rows, CMA-ES's population)."""

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        """Rollouts of the rows of ``params`` (N, P), equal to N calls of ``rollout`` in order."""
        ...


@dataclass(frozen=True)
class Trial:
    """One rollout of a relearning run. ``exploratory`` trials carry exploration noise (eNAC) and are not
    candidates for the best parameters."""

    index: int
    reward: float
    success: bool
    trajectory: np.ndarray
    params: np.ndarray
    exploratory: bool = False


@dataclass(frozen=True)
class RelearningResult:
    """History of a run and its best noise-free trial (a successful one if any)."""

    history: list[Trial]
    best_params: np.ndarray
    best_reward: float
    success: bool
    reason: str
    seed: int
    method: str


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


class Recorder:
    """Runs the rollouts of a method, records them as trials and ends the run when a stopping rule holds.

    Stopping rules (4.5.5), tested after each noise-free trial: ``stop_on_success`` (|xi_T - xi^g| < d and no
    collision, as the problem defines success) and ``reward_threshold`` R_t (4.35); after any trial: the
    budget; before any trial: ``cancel``.
    """

    def __init__(
        self,
        problem: RelearningProblem,
        budget: int,
        rng: np.random.Generator,
        *,
        on_trial: Callable[[Trial], None] | None = None,
        cancel: threading.Event | None = None,
        stop_on_success: bool = True,
        reward_threshold: float | None = None,
    ) -> None:
        self.problem = problem
        self.budget = budget
        self.rng = rng
        self.on_trial = on_trial
        self.cancel = cancel
        self.stop_on_success = stop_on_success
        self.reward_threshold = reward_threshold
        self.history: list[Trial] = []
        self.lower, self.upper = check_bounds(*problem.bounds(), len(problem.initial_parameters()))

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
            if self.stop_on_success and trial.success:
                raise StopRelearning("success")
            if self.reward_threshold is not None and reward > self.reward_threshold:
                raise StopRelearning("reward threshold")
        if self.remaining <= 0:
            raise StopRelearning("budget")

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
        if isinstance(self.problem, BatchProblem):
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
        candidates = [t for t in self.history if not t.exploratory]
        if not candidates:  # cancelled before the first trial
            initial = np.asarray(self.problem.initial_parameters(), dtype=float)
            return RelearningResult(self.history, initial, -np.inf, False, reason, seed, method)
        best = max(candidates, key=lambda t: (t.success, t.reward))
        return RelearningResult(
            self.history, best.params.copy(), best.reward, best.success, reason, seed, method
        )
