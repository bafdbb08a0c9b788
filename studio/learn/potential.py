"""Acceleration modulation of the DS, after the potential-field method (thesis 5.2).

The command is the weighted sum (5.1) of the VITE-like DS to the goal (5.2), a DS on a moving attractor that
follows the two-frame GMR trajectory (5.3-5.4) and one Gaussian repulsor per obstacle (5.5).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, Repulsor, vite_acceleration
from studio.learn.gmr import product_of_gaussians, transform_gaussians


def repulsor_acceleration(position: np.ndarray, velocity: np.ndarray, repulsor: Repulsor) -> np.ndarray:
    r"""Acceleration (5.5) of one Gaussian repulsor, pointing away from its centre (algorithms.md, 5.5).

    Magnitude :math:`A_R \mathcal N(\xi; \mu_R, \Sigma_R)`, direction :math:`(\xi - \mu_R)/|\xi - \mu_R|`,
    plus
    ``repulsor.tangential`` times that magnitude along the part of the velocity orthogonal to the push.
    """
    offset = position - repulsor.centre
    d = len(offset)
    solved = np.linalg.solve(repulsor.covariance, offset)
    norm_const = np.sqrt((2.0 * np.pi) ** d * np.linalg.det(repulsor.covariance))
    magnitude = repulsor.amplitude * np.exp(-0.5 * offset @ solved) / norm_const
    distance = np.linalg.norm(offset)
    if distance < 1e-12:
        return np.zeros(d)
    away = offset / distance
    acceleration = magnitude * away
    if repulsor.tangential:
        along = velocity - (velocity @ away) * away
        if np.linalg.norm(along) < 1e-9:  # head-on: pick any direction orthogonal to the push
            along = np.roll(away, 1) - (np.roll(away, 1) @ away) * away
        acceleration = acceleration + repulsor.tangential * magnitude * along / np.linalg.norm(along)
    return acceleration


def two_frame_trajectory(
    means: Sequence[np.ndarray],
    covariances: Sequence[np.ndarray],
    origins: Sequence[np.ndarray],
    rotations: Sequence[np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Product of the GMR outputs of several frames, per time step (thesis 5.2.2).

    Frame j's GMR gives :math:`\mathcal N(\hat\xi_j(t), \hat\Sigma_j(t))` in its own coordinates; it is mapped
    to the world by :math:`A_j \hat\xi_j + b_j`, :math:`A_j \hat\Sigma_j A_j^T` and the frames are multiplied,
    :math:`p(\xi|t) = \prod_j p(\xi^{(j)}|t)`: :math:`\Sigma = (\sum_j \Sigma_j^{-1})^{-1}`,
    :math:`\xi^m = \Sigma \sum_j \Sigma_j^{-1} \xi_j`.

    Parameters
    ----------
    means : list of ndarray of shape (T, d)
        GMR means in each frame (e.g. start frame and goal frame).
    covariances : list of ndarray of shape (T, d, d)
    origins : list of ndarray of shape (d,)
        b_j, the frame origins in the world (start position, goal position).
    rotations : list of ndarray of shape (d, d), optional
        A_j; identity by default.

    Returns
    -------
    mean : ndarray of shape (T, d)
        xi^m(t), the attractor trajectory.
    covariance : ndarray of shape (T, d, d)
    """
    if not len(means) == len(covariances) == len(origins) >= 1:
        raise InvalidInput(
            "means, covariances and origins must list the same frames (at least one)", field="means"
        )
    world = [
        transform_gaussians(mean, cov, np.eye(mean.shape[1]) if rotations is None else rotations[j], origin)
        for j, (mean, cov, origin) in enumerate(zip(means, covariances, origins, strict=True))
    ]
    return product_of_gaussians([m for m, _ in world], [c for _, c in world])


@dataclass(frozen=True)
class PotentialFieldDS:
    r"""The acceleration-level system (5.1): :math:`\ddot\xi^d = \alpha_1\ddot\xi^{DS} + \alpha_2\ddot\xi^A +
    \alpha_3\sum_R\ddot\xi^R`.

    Parameters
    ----------
    attractor : ndarray of shape (T, d)
        xi^m(t), the learned trajectory followed by the moving attractor (5.3); it stops on its last point for
        t > T (5.4). Use :func:`two_frame_trajectory` to build it.
    weights : (float, float, float), default=(0.4, 0.4, 0.2)
        alpha_1, alpha_2, alpha_3 of (5.1), summing to 1.
    dt : float, default=0.01
        Time step [s].
    alpha, beta : float
        Gains of the DS to the goal (5.2) [1/s].
    alpha_attractor, beta_attractor : float
        Gains alpha_A, beta_A of the DS on the attractor (5.3) [1/s].
    """

    attractor: np.ndarray
    weights: tuple[float, float, float] = (0.4, 0.4, 0.2)
    dt: float = 0.01
    alpha: float = 10.0
    beta: float = 2.5
    alpha_attractor: float = 10.0
    beta_attractor: float = 2.5

    def __post_init__(self) -> None:
        if min(self.weights) < 0 or abs(sum(self.weights) - 1.0) > 1e-9:
            raise InvalidInput(f"weights must be >= 0 and sum to 1, got {self.weights!r}", field="weights")
        if not self.dt > 0:
            raise InvalidInput(f"dt must be > 0 [s], got {self.dt!r}", field="dt")

    def initial_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> DSState:
        """State at t = 0, at rest unless ``velocity`` is given."""
        position = np.asarray(position, dtype=float)
        velocity = np.zeros_like(position) if velocity is None else np.asarray(velocity, dtype=float)
        return DSState(0.0, position, velocity, gamma=0.0)

    def acceleration(self, state: DSState, context: Context) -> np.ndarray:
        """The command xi..^d of (5.1) at ``state``, reading goal and obstacles from ``context``."""
        k = min(int(round(state.t / self.dt)), len(self.attractor) - 1)  # (5.4)
        to_goal = vite_acceleration(state.position, state.velocity, context.goal, self.alpha, self.beta)
        to_attractor = vite_acceleration(
            state.position, state.velocity, self.attractor[k], self.alpha_attractor, self.beta_attractor
        )
        repulsion = np.zeros_like(state.position)
        for repulsor in context.obstacles:
            repulsion = repulsion + repulsor_acceleration(state.position, state.velocity, repulsor)
        a1, a2, a3 = self.weights
        return a1 * to_goal + a2 * to_attractor + a3 * repulsion

    def step(self, state: DSState, context: Context) -> DSState:
        """One semi-implicit Euler step of ``dt``: velocity first, then position."""
        velocity = state.velocity + self.dt * self.acceleration(state, context)
        position = state.position + self.dt * velocity
        return DSState(state.t + self.dt, position, velocity, gamma=0.0)
