"""One interface for every relearning method (thesis 4.5, 4.7; CMA-ES as a modern baseline).

A :class:`RelearningProblem` bundles what a rollout needs (arm or point, scene, start, goal, model, reward)
and exposes only parameters, their bounds and rollouts. :func:`~studio.learn.improve.registry.run` dispatches
to a method, counts every rollout as a trial, calls ``on_trial`` after each, checks ``cancel`` between trials
and returns the history and the best parameters. The first trial always uses the unmodified parameters, so
no learning happens when the plain DS already succeeds (4.5.5).

The methods run their trials through :class:`~studio.learn.improve.recorder.Recorder`, which applies the
stopping rules (:data:`STOPS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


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
class BatchExploringProblem(ExploringProblem, Protocol):
    """An exploring problem that rolls out several noisy episodes at once (eNAC's episodes of one update)."""

    def explore_batch(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray]]:
        """``count`` noisy rollouts around ``params`` and their psi, as ``count`` calls of ``explore``."""
        ...


@runtime_checkable
class RewindableExploringProblem(BatchExploringProblem, Protocol):
    """A batch-exploring problem that says where each episode's draws end in the rng, so that eNAC can roll
    episodes ahead of its regressions and rewind the draws of those an update leaves unused."""

    def explore_ahead(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray, dict[str, Any]]]:
        """``explore_batch``, each episode with ``rng.bit_generator.state`` right after its draws."""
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


STOPS: tuple[str, ...] = ("reached", "threshold", "convergence")
"""The stopping rules of 4.5.5: the goal reached without contact, r_q > R_t (4.35), convergence."""


@dataclass(frozen=True)
class RelearningResult:
    """History of a run and its best noise-free trial (a successful one if any).

    ``trials_to_reached``, ``trials_to_threshold`` and ``trials_to_convergence`` count the trials up to and
    including the first noise-free trial that reached the goal, the first whose reward exceeded
    ``threshold`` (R_t), and the end of the iteration where the method's convergence test held; None where
    the run ended before it.
    """

    history: list[Trial]
    best_params: np.ndarray
    best_reward: float
    success: bool
    reason: str
    seed: int
    method: str
    stop: str = "reached"
    threshold: float | None = None
    trials_to_reached: int | None = None
    trials_to_threshold: int | None = None
    trials_to_convergence: int | None = None
