"""The modulation weight gamma(t) and the joint-limit factor L of the modulated DS (thesis 4.4.1, 4.5).

gamma weighs the learned speed profile against the VITE-like DS in (4.3): version 1 is a fixed parabola
(4.4), version 2 a second-order system shaped by tau (4.5-4.8). L slows each coordinate near its joint
limits (4.9-4.11).
"""

from __future__ import annotations

import numpy as np

from studio.exceptions import InvalidInput

TAU_RANGE: tuple[float, float] = (35.0, 170.0)
"""Accepted range of the shape parameter tau of gamma version 2 (thesis 4.4.1)."""

GAMMA_EPSILON = 0.05
"""epsilon of alpha_gamma = tau (epsilon + gamma^2) (4.5)."""

GAMMA_TIME_SCALE = 0.24
"""Length of the modulation, in the time unit of (4.5-4.7). The thesis does not state that unit; with this
one, tau = 35 (the thesis's default) is the smallest tau whose gamma reaches 0 by t = T, as fig. 4.3
describes."""


def gamma_v1(t: float | np.ndarray, duration: float) -> float | np.ndarray:
    """Modulation weight version 1, gamma(t) = ((T - t) / T)^2 for t <= T and 0 after (4.4)."""
    s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    return (1.0 - s) ** 2


def check_tau(tau: float) -> float:
    """Return ``tau`` as a float, or raise :class:`InvalidInput` if it is outside [35, 170] (thesis 4.4.1)."""
    if not TAU_RANGE[0] <= tau <= TAU_RANGE[1]:
        raise InvalidInput(f"tau must be in [{TAU_RANGE[0]:g}, {TAU_RANGE[1]:g}], got {tau!r}", field="tau")
    return float(tau)


def gamma_v2_step(gamma: float, gamma_velocity: float, tau: float, ds: float) -> tuple[float, float]:
    r"""One Euler step of gamma version 2 (4.5-4.7), in the time unit of :data:`GAMMA_TIME_SCALE`.

    :math:`\ddot\gamma = \alpha_\gamma(-\dot\gamma - \beta_\gamma \gamma)` with
    :math:`\alpha_\gamma = \tau(\epsilon + \gamma^2)`, :math:`\beta_\gamma = \tau/5`. gamma is kept in [0, 1],
    the range of (4.4): once it reaches 0 it stays there.
    """
    if gamma <= 0.0:
        return 0.0, 0.0
    alpha_gamma = tau * (GAMMA_EPSILON + gamma**2)
    gamma_acceleration = alpha_gamma * (-gamma_velocity - tau / 5.0 * gamma)
    gamma_velocity = gamma_velocity + ds * gamma_acceleration
    gamma = gamma + ds * gamma_velocity
    if gamma <= 0.0:
        return 0.0, 0.0
    return min(gamma, 1.0), gamma_velocity


def gamma_v2(n_steps: int, tau: float = 35.0) -> np.ndarray:
    """Profile of gamma version 2 over a modulation of ``n_steps`` steps, shape (n_steps + 1,) (4.5-4.8)."""
    tau = check_tau(tau)
    ds = GAMMA_TIME_SCALE / n_steps
    gamma, gamma_velocity = 1.0, 0.0  # (4.8)
    profile = np.empty(n_steps + 1)
    profile[0] = gamma
    for k in range(n_steps):
        gamma, gamma_velocity = gamma_v2_step(gamma, gamma_velocity, tau, ds)
        profile[k + 1] = gamma
    return profile


def joint_limit_factor(position: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    r"""Speed factor L per coordinate (4.10-4.11): 1 at mid-range, near 0 at the limits, 0 outside.

    :math:`F = 1 - |\operatorname{arctanh}(1.52 (\xi - \xi_{mean}) / (\xi_{max} - \xi_{min}))|^{10}`.
    """
    position = np.asarray(position, dtype=float)
    mean = 0.5 * (lower + upper)
    z = np.clip(1.52 * (position - mean) / (upper - lower), -0.999, 0.999)
    factor = 1.0 - limit_weight(z)
    inside = (position >= lower) & (position <= upper)
    return np.where(inside, np.clip(factor, 0.0, 1.0), 0.0)


def limit_weight(z: np.ndarray) -> np.ndarray:
    """|arctanh(z)|^10 of (4.10), element by element."""
    return np.abs(np.arctanh(np.asarray(z, dtype=float))) ** 10
