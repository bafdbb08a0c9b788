"""A GMR-modulated policy and a pure-numpy reaching problem built on it (thesis 4.5.1, 4.6).

The parameters are the GMM output means mu_k (K x o, flattened component-major). With time-indexed GMR the
responsibilities h_k(t) depend on time only, so the profile is linear in them, d xi^(t) / d mu_k = h_k(t) I
(algorithms.md), and a new parameter vector costs one matrix product, not a new GMR.
"""

from __future__ import annotations

import abc
import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, ModulatedDS, Repulsor, integrate
from studio.learn.gmr import GMRResult
from studio.learn.improve.base import Rollout
from studio.learn.rewards import reward, task_success, time_to_goal


@dataclass(frozen=True)
class GMRPolicy:
    r"""The velocity profile xi.^m(t; mu) of GMR and the Gaussian exploration policy around it (4.12).

    Attributes
    ----------
    profile0 : ndarray of shape (T, o)
        GMR mean for the initial means (``GMRResult.mean``).
    responsibilities : ndarray of shape (T, K)
        h_k(t) (``GMRResult.responsibilities``).
    means0 : ndarray of shape (K, o)
        The initial output means mu_k (``gmm.means_[:, out_idx]``).
    covariance : ndarray of shape (T, o, o)
        GMR covariance Sigma(t) (``GMRResult.covariance``), the exploration covariance.
    exploration_scale : float, default=1
        Exploration uses ``exploration_scale**2 * covariance``.
    """

    profile0: np.ndarray
    responsibilities: np.ndarray
    means0: np.ndarray
    covariance: np.ndarray
    exploration_scale: float = 1.0

    @classmethod
    def from_gmr(
        cls, result: GMRResult, output_means: np.ndarray, exploration_scale: float = 1.0
    ) -> GMRPolicy:
        """From a ``GMRResult`` (mean, covariance, responsibilities) and the GMM's output means (K, o)."""
        return cls(
            np.asarray(result.mean),
            np.asarray(result.responsibilities),
            np.asarray(output_means, dtype=float),
            np.asarray(result.covariance),
            exploration_scale,
        )

    @property
    def n_parameters(self) -> int:
        """P = K * o."""
        return self.means0.size

    def profile(self, params: np.ndarray) -> np.ndarray:
        """xi.^m(t) (T, o) for the means ``params`` (K * o,) or a population (N, K * o) -> (T, N, o)."""
        shift = np.asarray(params, dtype=float).reshape(-1, *self.means0.shape) - self.means0  # (N, K, o)
        n, (k, o) = len(shift), self.means0.shape
        # As (T, N * o) matrices: a matrix product and a plain sum, 20x faster than einsum's (T, N, o).
        flat = self.responsibilities @ shift.transpose(1, 0, 2).reshape(k, n * o) + np.tile(self.profile0, n)
        profiles = flat.reshape(len(flat), n, o)
        return profiles[:, 0] if np.ndim(params) == 1 else profiles

    @functools.cached_property
    def _exploration(self) -> np.ndarray:
        """The Cholesky factor L(t) of the exploration covariance S(t) = L L^T of (4.12) and L(t)^-T, as
        (T, 2o, o) stacked ``[L; L^-T]``, computed once: a draw z gives the noise L z and S^-1 (L z) = L^-T z,
        two products of one einsum instead of a linear solve per time step."""
        chol = np.linalg.cholesky(self.exploration_scale**2 * self.covariance)
        inverse = np.tril(np.linalg.inv(chol))  # exactly lower triangular, as L is
        return np.concatenate([chol, inverse.transpose(0, 2, 1)], axis=1)

    def sample(self, params: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        r"""A noisy profile xi.^r ~ N(xi.^m(t), S(t)) (4.12) and its score
        :math:`\psi = \sum_t \nabla_\mu \ln\rho = \sum_t h_k(t) S(t)^{-1}(\dot\xi^r_t - \dot\xi^m_t)` (P,)."""
        mean = self.profile(params)
        both = np.einsum("tij,tj->ti", self._exploration, rng.standard_normal(mean.shape))
        o = mean.shape[1]
        return mean + both[:, :o], (self.responsibilities.T @ both[:, o:]).ravel()

    def sample_batch(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """``count`` calls of :meth:`sample` as arrays, bit for bit: the noisy profiles (T, count, o), their
        psi (count, P) and the rng's state right after each one's draws."""
        mean = self.profile(params)
        draws, states = [], []
        for _ in range(count):
            draws.append(rng.standard_normal(mean.shape))
            states.append(rng.bit_generator.state)
        both = np.einsum("tij,btj->bti", self._exploration, np.array(draws))  # (count, T, 2o)
        o = mean.shape[1]
        psis = (self.responsibilities.T @ both[..., o:]).reshape(count, -1)
        return (mean + both[..., :o]).transpose(1, 0, 2), psis, states


def sphere_collision(obstacles: Sequence[Repulsor]) -> Callable[[np.ndarray], np.ndarray]:
    """Collision test ``blocked(position (..., d)) -> bool (...)`` against the obstacles' spheres."""

    spheres = [(np.asarray(o.centre, dtype=float), float(o.radius) ** 2) for o in obstacles]

    def blocked(position: np.ndarray) -> np.ndarray:
        hit = np.zeros(np.shape(position)[:-1], dtype=bool)
        for centre, radius_squared in spheres:
            offset = position - centre
            hit |= (offset * offset).sum(axis=-1) < radius_squared
        return hit

    return blocked


def check_free(start: np.ndarray, goal: np.ndarray, obstacles: Sequence[Repulsor]) -> None:
    """Raise :class:`InvalidInput` when the start or the goal lies inside an obstacle's sphere."""
    blocked = sphere_collision(obstacles)
    if np.any(blocked(np.asarray(start, dtype=float))):
        raise InvalidInput("the start lies inside an obstacle", field="start")
    if np.any(blocked(np.asarray(goal, dtype=float))):
        raise InvalidInput("the goal lies inside an obstacle", field="goal")


def score_rollout(
    t: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    collided: bool,
    first_velocity: np.ndarray,
    goal: np.ndarray,
    weights: tuple[float, float, float, float],
    tolerance: float,
) -> Rollout:
    """A :class:`Rollout` scored by (4.14-4.15); success is |xi_T - xi^g| < tolerance without collision."""
    r = reward(t, position, velocity, first_velocity, goal, c=weights, tolerance=tolerance)
    info = {
        "t": t,
        "velocity": velocity,
        "collided": collided,
        "final_distance": float(np.linalg.norm(position[-1] - goal)),
        "time_to_goal": time_to_goal(t, position, goal, tolerance),
    }
    return Rollout(r, not collided and task_success(position[-1], goal, tolerance), position, info)


class ProfileRollouts(abc.ABC):
    """The rollouts of a problem whose parameters are the output means of a :class:`GMRPolicy`.

    A subclass has ``policy`` and ``simulate(profiles (T, N, o)) -> list[Rollout]``; this gives it the
    noise-free ``rollout`` / ``rollout_batch`` and the exploring ``explore`` / ``explore_batch`` of
    :mod:`studio.learn.improve.base`.
    """

    policy: GMRPolicy

    @abc.abstractmethod
    def simulate(self, modulation: np.ndarray) -> list[Rollout]:
        """One Rollout for each of the N profiles (T, N, o)."""

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        """Noise-free rollout of the profile for ``params``."""
        del rng  # Deterministic.
        return self.simulate(self.policy.profile(params)[:, None, :])[0]

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        """Noise-free rollouts of the rows of ``params`` (N, P), integrated together."""
        del rng  # Deterministic.
        return self.simulate(self.policy.profile(np.atleast_2d(params)))

    def explore(self, params: np.ndarray, rng: np.random.Generator) -> tuple[Rollout, np.ndarray]:
        """A rollout of the DS modulated by a noisy profile xi.^r (4.12) and its score psi (P,)."""
        noisy, psi = self.policy.sample(params, rng)
        return self.simulate(noisy[:, None, :])[0], psi

    def explore_batch(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray]]:
        """``count`` noisy profiles (4.12) integrated together, with their psi; the same draws as ``count``
        calls of :meth:`explore`."""
        return [(rollout, psi) for rollout, psi, _ in self.explore_ahead(params, count, rng)]

    def explore_ahead(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray, dict[str, Any]]]:
        """:meth:`explore_batch`, each episode with the rng's state right after its draws (to rewind)."""
        noisy, psis, states = self.policy.sample_batch(params, count, rng)
        return list(zip(self.simulate(noisy), psis, states, strict=True))


@dataclass(frozen=True)
class ModulatedDSProblem(ProfileRollouts):
    """Reaching with the modulated DS (4.3) from ``start`` to ``goal``, blocked by spherical obstacles.

    A kinematic, pure-numpy :class:`~studio.learn.improve.base.RelearningProblem`, also exploring and
    batched: parameters are the GMM output means, the reward is (4.14-4.15) against the first trial's
    profile, success is |xi_T - xi^g| < tolerance without collision. A rollout that touches an obstacle
    stops there. ``limits`` (lower, upper) turn on the joint-limit factor L (4.9-4.11) for joint-space use.
    """

    policy: GMRPolicy
    start: np.ndarray
    goal: np.ndarray
    lower_bounds: np.ndarray
    upper_bounds: np.ndarray
    obstacles: list[Repulsor] = field(default_factory=list)
    n_steps: int = 300
    dt: float = 0.01
    alpha: float = 10.0
    beta: float = 2.5
    tau: float = 35.0
    weights: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0)
    tolerance: float = 0.01
    limits: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.n_steps < len(self.policy.profile0):
            raise InvalidInput(
                f"n_steps must be >= the profile length {len(self.policy.profile0)}, got {self.n_steps}",
                field="n_steps",
            )
        check_free(self.start, self.goal, self.obstacles)

    def initial_parameters(self) -> np.ndarray:
        """The GMM output means, flattened (K * o,)."""
        return self.policy.means0.ravel().copy()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounds given, (P,) each."""
        return np.asarray(self.lower_bounds, dtype=float), np.asarray(self.upper_bounds, dtype=float)

    def simulate(self, modulation: np.ndarray) -> list[Rollout]:
        """Roll out the DS modulated by each of N profiles (T, N, o) together; one Rollout each."""
        n = modulation.shape[1]
        lower, upper = (None, None) if self.limits is None else self.limits
        ds = ModulatedDS(modulation, self.dt, self.alpha, self.beta, "v2", self.tau, lower, upper)
        state = ds.initial_state(np.tile(np.asarray(self.start, dtype=float), (n, 1)))
        context = Context(np.asarray(self.goal, dtype=float), list(self.obstacles))
        trajectory = integrate(ds, state, context, self.n_steps, blocked=sphere_collision(self.obstacles))
        return [
            score_rollout(
                trajectory.t,
                trajectory.position[:, i],
                trajectory.velocity[:, i],
                bool(trajectory.blocked[i]),
                self.policy.profile0,
                np.asarray(self.goal, dtype=float),
                self.weights,
                self.tolerance,
            )
            for i in range(n)
        ]


def toy_reaching_problem(
    start: Sequence[float] = (0.0, 0.0),
    goal: Sequence[float] = (1.0, 0.0),
    obstacle: Sequence[float] | None = (0.5, 0.0),
    radius: float = 0.1,
    n_components: int = 5,
    speed_limit: float = 1.5,
) -> ModulatedDSProblem:
    """A 2-D point reaching problem: a bell-shaped demonstrated speed along +x over 1 s, encoded by K
    time-indexed components, and a disc obstacle on the straight path (tests, benchmarks, docs).

    Bounds are +-``speed_limit`` [m/s] on every output mean, as from a speed specification (4.7.1).
    """
    duration, dt = 1.0, 0.01
    t = np.arange(int(round(duration / dt))) * dt
    centres = (np.arange(n_components) + 0.5) / n_components * duration
    weights = np.exp(-0.5 * ((t[:, None] - centres) / (0.5 * duration / n_components)) ** 2)
    responsibilities = weights / weights.sum(axis=1, keepdims=True)  # (T, K)
    bell = 30.0 * centres**2 * (1.0 - centres) ** 2 * np.linalg.norm(np.subtract(goal, start))
    direction = np.subtract(goal, start) / np.linalg.norm(np.subtract(goal, start))
    means = bell[:, None] * direction  # (K, 2)
    policy = GMRPolicy(
        responsibilities @ means, responsibilities, means, np.tile(0.04 * np.eye(2), (len(t), 1, 1))
    )
    obstacles = (
        []
        if obstacle is None
        else [Repulsor(np.asarray(obstacle, float), 0.01 * np.eye(2), 0.0, 0.0, radius)]
    )
    size = policy.n_parameters
    return ModulatedDSProblem(
        policy, np.asarray(start, float), np.asarray(goal, float), np.full(size, -speed_limit),
        np.full(size, speed_limit), obstacles,
    )  # fmt: skip
