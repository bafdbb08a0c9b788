"""Relearning problems of chapter 5: the repulsor's parameters (5.3.2) and the learned DS's centres (5.5.1).

Both are kinematic, pure-numpy :class:`~studio.learn.improve.base.RelearningProblem` s scored like
:class:`~studio.learn.improve.policy.ModulatedDSProblem` (4.14-4.15; success without collision). The learned
DS's rollouts of a population (Taguchi's rows) are stepped together (:class:`CentresDS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, Repulsor, integrate
from studio.learn.gaussian import log_gaussian
from studio.learn.gmr import ConditionalGMM, condition
from studio.learn.improve.base import Rollout
from studio.learn.improve.policy import check_free, score_rollout, sphere_collision
from studio.learn.improve.taguchi import acceleration_bounds
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS


def _scored(problem: RepulsorProblem | LearnedDSProblem, ds: Any, context: Context) -> list[Rollout]:
    """Integrate ``ds`` from the problem's start, blocked by its spherical obstacles, and score it (4.14-4.15)
    against the first trial's velocity: one Rollout, or one per system when ``ds`` steps N of them."""
    n = getattr(ds, "systems", None)
    start = problem.start if n is None else np.tile(problem.start, (n, 1))
    trajectory = integrate(
        ds, ds.initial_state(start), context, problem.n_steps, blocked=sphere_collision(problem.obstacles)
    )
    rows = [(trajectory.position, trajectory.velocity, trajectory.blocked)] if n is None else [
        (trajectory.position[:, i], trajectory.velocity[:, i], trajectory.blocked[i]) for i in range(n)
    ]  # fmt: skip
    return [
        score_rollout(
            trajectory.t,
            position,
            velocity,
            bool(blocked),
            problem._first_velocity,
            context.goal,
            problem.weights,
            problem.tolerance,
        )  # fmt: skip
        for position, velocity, blocked in rows
    ]


@dataclass(frozen=True, eq=False)
class CentresDS:
    r"""N copies of a learned DS (5.6-5.10) stepped together, copy n with its own output centres
    :math:`\mu_{k,\ddot\xi}` (N, K, d): the acceleration is GMR's conditional mean (5.8) as
    :meth:`LearnedDS.acceleration` computes it, row by row (its covariance, which the DS does not use, is
    not computed), so each copy steps as ``ds.with_output_means(centres[n])`` alone does."""

    ds: LearnedDS
    conditional: ConditionalGMM
    centres: np.ndarray

    @property
    def systems(self) -> int:
        """N."""
        return len(self.centres)

    def initial_state(self, position: np.ndarray) -> DSState:
        """The N systems at ``position`` (N, d), at rest."""
        return self.ds.initial_state(position)

    def step(self, state: DSState, context: Context) -> DSState:
        """:meth:`LearnedDS.step` of every copy."""
        c, dt = self.conditional, self.ds.dt
        query = np.concatenate([state.position, state.velocity], axis=-1)  # (N, 2d)
        diff = (query[None] - c.mean_in[:, None, :]).transpose(1, 0, 2)  # (N, K, 2d)
        log_h = log_gaussian(query, c.mean_in, c.chol_inv, c.log_det) + c.log_prior  # (N, K)
        h = np.exp(log_h - log_h.max(axis=1, keepdims=True))
        h /= h.sum(axis=1, keepdims=True)
        xi_k = self.centres + np.matmul(diff[..., None, :], c.gain_t)[..., 0, :]  # (N, K, d)
        acceleration = np.matmul(h[:, None, :], xi_k)[:, 0, :]  # (5.8)
        if self.ds.attract:
            acceleration = acceleration + self.ds.attract * (context.goal - state.position)
        velocity = state.velocity + dt * acceleration
        return DSState(state.t + dt, state.position + dt * velocity, velocity, gamma=0.0)


@dataclass(frozen=True)
class RepulsorProblem:
    """Learn A_R and an isotropic Sigma_R = sigma_R^2 I of every repulsor for one setup (thesis 5.3.2).

    Parameters are [A_R, sigma_R] per obstacle (P = 2 x obstacles); the speed of the first trial is the
    attractor trajectory's speed d xi^m / dt.

    Attributes
    ----------
    ds : PotentialFieldDS
    start, goal : ndarray of shape (d,)
    obstacles : list of Repulsor
        Initial repulsors; ``radius`` is the body used by the collision test.
    amplitude_bounds : (float, float)
        Range of A_R.
    sigma_bounds : (float, float)
        Range of sigma_R [m].
    """

    ds: PotentialFieldDS
    start: np.ndarray
    goal: np.ndarray
    obstacles: list[Repulsor]
    amplitude_bounds: tuple[float, float] = (0.0, 100.0)
    sigma_bounds: tuple[float, float] = (0.02, 0.3)
    n_steps: int = 300
    weights: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0)
    tolerance: float = 0.01
    _first_velocity: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.obstacles:
            raise InvalidInput("RepulsorProblem needs at least one obstacle", field="obstacles")
        check_free(self.start, self.goal, self.obstacles)
        first = np.diff(self.ds.attractor, axis=0, prepend=self.ds.attractor[:1]) / self.ds.dt
        object.__setattr__(self, "_first_velocity", first)

    def initial_parameters(self) -> np.ndarray:
        """[A_R, sigma_R] of each obstacle, flattened; sigma_R from the trace of Sigma_R."""
        return np.array(
            [[r.amplitude, np.sqrt(np.trace(r.covariance) / len(r.centre))] for r in self.obstacles]
        ).ravel()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``amplitude_bounds`` and ``sigma_bounds`` repeated per obstacle."""
        lower = np.tile([self.amplitude_bounds[0], self.sigma_bounds[0]], len(self.obstacles))
        upper = np.tile([self.amplitude_bounds[1], self.sigma_bounds[1]], len(self.obstacles))
        return lower, upper

    def repulsors(self, params: np.ndarray) -> list[Repulsor]:
        """The repulsors for ``params`` (P,)."""
        pairs = np.reshape(params, (len(self.obstacles), 2))
        return [
            replace(r, amplitude=float(a), covariance=float(s) ** 2 * np.eye(len(r.centre)))
            for r, (a, s) in zip(self.obstacles, pairs, strict=True)
        ]

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        """The potential-field DS with the repulsors of ``params``."""
        del rng  # Deterministic.
        goal = np.asarray(self.goal, dtype=float)
        context = Context(goal, self.repulsors(params))
        return _scored(self, self.ds, context)[0]


@dataclass(frozen=True)
class LearnedDSProblem:
    """Learn the output centres mu_k,xi.. of a learned DS (thesis 5.5.1), bounded by +-``limit`` [m/s^2].

    The speed of the first trial is that of the unmodified learned DS from ``start``.
    """

    ds: LearnedDS
    start: np.ndarray
    goal: np.ndarray
    obstacles: list[Repulsor] = field(default_factory=list)
    limit: float = 1.0
    n_steps: int = 300
    weights: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0)
    tolerance: float = 0.01
    _first_velocity: np.ndarray = field(init=False, repr=False, compare=False)
    _conditional: ConditionalGMM = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_free(self.start, self.goal, self.obstacles)
        d = self.ds.dim  # GMR of the acceleration on [xi; xi.] (5.8): the output centres do not enter it
        object.__setattr__(self, "_conditional", condition(self.ds.gmm, range(2 * d), range(2 * d, 3 * d)))
        first = integrate(
            self.ds, self.ds.initial_state(self.start), Context(np.asarray(self.goal)), self.n_steps
        )
        object.__setattr__(self, "_first_velocity", first.velocity)

    def initial_parameters(self) -> np.ndarray:
        """The GMM's output centres, flattened (K * d,)."""
        return self.ds.output_means.ravel()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """+-``limit`` on every centre (:func:`~studio.learn.improve.taguchi.acceleration_bounds`)."""
        return acceleration_bounds(self.ds.dim, len(self.ds.output_means), self.limit)

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        """The learned DS with output centres ``params``, step by step, blocked by the obstacles."""
        del rng  # Deterministic.
        ds = self.ds.with_output_means(params)
        goal = np.asarray(self.goal, dtype=float)
        return _scored(self, ds, Context(goal))[0]

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        """The rows of ``params`` (N, K * d) stepped together (:class:`CentresDS`), equal to N calls of
        :meth:`rollout`."""
        del rng  # Deterministic.
        centres = np.reshape(params, (len(params), -1, self.ds.dim))
        ds = CentresDS(self.ds, self._conditional, centres)
        return _scored(self, ds, Context(np.asarray(self.goal, dtype=float)))
