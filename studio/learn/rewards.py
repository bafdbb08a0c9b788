"""Rewards and fitness of a reproduction (thesis 4.5.2, 4.7.1, A.1): pure functions of trajectories.

Norms are Euclidean per time step; sums run over the steps of the trajectory. Rewards are <= 0 (0 is best);
the fitness of the Taguchi method and CMA-ES is their absolute value (4.40-4.41).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _speed_difference(velocity: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """|xi._t - xi.^m_t| over the steps both share; the reference speed is 0 after its end."""
    padded = np.zeros_like(velocity)
    n = min(len(velocity), len(reference))
    padded[:n] = reference[:n]
    return np.linalg.norm(velocity - padded, axis=1)


def task_success(final_position: np.ndarray, goal: np.ndarray, tolerance: float) -> bool:
    """The task-success test |xi_T - xi^g| < d (4.5.5)."""
    return bool(np.linalg.norm(np.asarray(final_position) - np.asarray(goal)) < tolerance)


def time_to_goal(t: np.ndarray, position: np.ndarray, goal: np.ndarray, tolerance: float) -> float:
    """T^g [s]: the first time the trajectory is within ``tolerance`` of the goal, else its duration."""
    inside = np.flatnonzero(np.linalg.norm(position - goal, axis=1) < tolerance)
    return float(t[inside[0]] if len(inside) else t[-1])


def reward_first_version(
    noisy_speed: np.ndarray,
    first_modulation: np.ndarray,
    final_position: np.ndarray,
    goal: np.ndarray,
    *,
    c1: float = 1.0,
    c2: float = 100.0,
) -> float:
    r"""Reward of the first version (4.13) on the noisy modulation xi.^r.

    :math:`r_q = \sum_t -c_1|\dot\xi^r_t - \dot\xi^m_{t,q=1}| - c_2|\xi_T^r - \xi^g|`.
    """
    similarity = _speed_difference(noisy_speed, first_modulation).sum()
    return float(-c1 * similarity - c2 * np.linalg.norm(final_position - goal))


def reward(
    t: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    first_modulation: np.ndarray,
    goal: np.ndarray,
    *,
    c: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0),
    tolerance: float = 0.01,
) -> float:
    r"""Reward of the second version (4.14-4.15) on the simulated states xi^s.

    :math:`r_q = \sum_t (-c_1|\dot\xi^s_t - \dot\xi^m_{t,q=1}| - c_2|\dot\xi^s_t - \dot\xi^s_{t-1}|)
    - c_3|\xi^s_T - \xi^g| - c_4 T^g`.

    Parameters
    ----------
    t : ndarray of shape (N,)
        Times [s].
    position, velocity : ndarray of shape (N, d)
        xi^s and xi.^s.
    first_modulation : ndarray of shape (T, d)
        xi.^m of the first trial (the unmodified GMR profile); 0 after its end.
    goal : ndarray of shape (d,)
    c : (c1, c2, c3, c4)
        Weights of the four terms.
    tolerance : float, default=0.01
        d of the success test, used to find T^g (:func:`time_to_goal`).
    """
    c1, c2, c3, c4 = c
    similarity = _speed_difference(velocity, first_modulation).sum()
    smoothness = np.linalg.norm(np.diff(velocity, axis=0), axis=1).sum()
    distance = np.linalg.norm(position[-1] - goal)
    duration = time_to_goal(t, position, goal, tolerance)
    return float(-c1 * similarity - c2 * smoothness - c3 * distance - c4 * duration)


def reward_batch(
    t: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    first_modulation: np.ndarray,
    goal: np.ndarray,
    *,
    c: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0),
    tolerance: float = 0.01,
) -> np.ndarray:
    """:func:`reward` (4.14-4.15) of N trajectories at once: ``position``, ``velocity`` (S, N, d) -> (N,),
    equal to N calls of :func:`reward` to rounding (the sums run in another order)."""
    c1, c2, c3, c4 = c
    padded = np.zeros_like(velocity[:, 0])
    n = min(len(velocity), len(first_modulation))
    padded[:n] = first_modulation[:n]
    similarity = _norms(velocity - padded[:, None]).sum(axis=0)
    smoothness = _norms(np.diff(velocity, axis=0)).sum(axis=0)
    distance = _norms(position[-1] - goal)
    inside = _norms(position - goal) < tolerance
    duration = np.where(inside.any(axis=0), t[inside.argmax(axis=0)], t[-1])
    return -c1 * similarity - c2 * smoothness - c3 * distance - c4 * duration


def _norms(x: np.ndarray) -> np.ndarray:
    """Euclidean norms over the last axis (3x faster than ``np.linalg.norm`` on short rows)."""
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def reward_forbidden_volume(
    position: np.ndarray,
    velocity: np.ndarray,
    first_modulation: np.ndarray,
    goal: np.ndarray,
    inside: Callable[[np.ndarray], np.ndarray],
    *,
    c: tuple[float, float, float] = (0.1, 10.0, 100.0),
) -> float:
    r"""Reward with a forbidden volume V (A.1-A.2).

    :math:`r_q = \sum_t (-c_1|\dot\xi^s_t - \dot\xi^m_{t,q=1}| + c_2 P_t) - c_3|\xi^s_T - \xi^g|`, with
    :math:`P_t = -1` when the end-effector is in V at step t, else 0 (A.2).

    Parameters
    ----------
    inside : callable
        ``inside(position (N, d)) -> bool (N,)``, membership of V.
    """
    c1, c2, c3 = c
    similarity = _speed_difference(velocity, first_modulation).sum()
    penalty = -np.count_nonzero(inside(position))  # sum_t P_t
    return float(-c1 * similarity + c2 * penalty - c3 * np.linalg.norm(position[-1] - goal))


def fitness(reward_value: float) -> float:
    """Fitness f = |r_q| (4.40-4.41): positive, smaller is better."""
    return abs(float(reward_value))
