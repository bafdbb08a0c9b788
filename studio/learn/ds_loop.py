"""The whole-trajectory loop of :meth:`ModulatedDS.run`: n steps toward a fixed goal for N systems (4.1-4.11).

gamma (4.4-4.8) does not depend on the state, so its schedule is computed once (and cached); every
coordinate of every system is independent of the others (4.1-4.3, 4.9-4.11), so all of them are stepped
together on flat (N * d,) arrays, in one compiled loop over steps and coordinates. The step is that of
:meth:`ModulatedDS.step` with (4.1-4.3) folded into one affine map per step,
xi.^d = a_j xi.^r + b_j (xi^g - xi) + gamma_j xi.^m_j with a_j = (1 - gamma_j)(1 - dt alpha) and
b_j = (1 - gamma_j) dt alpha beta: equal to stepping one by one to rounding (1e-12), not bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Protocol

import numpy as np

from studio.learn.modulation import GAMMA_TIME_SCALE, gamma_v1, gamma_v2_step, joint_limit_factor

LIMIT_GAIN = 1.52
"""The factor of (xi - xi_mean) / (xi_max - xi_min) inside arctanh in (4.10)."""
LIMIT_CLIP = 0.999
"""|z| of (4.10) is clipped here, as :func:`~studio.learn.modulation.joint_limit_factor` clips it."""


class LoopDS(Protocol):
    """What the loop reads of a :class:`~studio.learn.dynamics.ModulatedDS` (its settings, 4.1-4.11)."""

    modulation: np.ndarray | None
    dt: float
    alpha: float
    beta: float
    gamma: str
    tau: float
    lower: np.ndarray | None
    upper: np.ndarray | None


class LoopState(Protocol):
    """What the loop reads of a :class:`~studio.learn.dynamics.DSState`."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    gamma: float
    gamma_velocity: float


def run_steps(
    ds: LoopDS, state: LoopState, goal: np.ndarray, n_steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``n_steps`` of ``ds`` from ``state`` toward ``goal`` (broadcast to the state's shape).

    Returns t (n_steps+1,), position and velocity (n_steps+1, *shape) and gamma (n_steps+1,).
    """
    n = 0 if ds.modulation is None else len(ds.modulation)
    times, steps, used, gammas = _schedule(
        ds.gamma, ds.tau, ds.dt, n, float(state.t), float(state.gamma), float(state.gamma_velocity), n_steps
    )
    position, velocity = _run(ds, state, goal, steps, used)
    return np.array(times), position, velocity, np.array(gammas)


@lru_cache(maxsize=64)
def _schedule(
    version: str, tau: float, dt: float, n: int, t0: float, gamma0: float, gamma_v0: float, n_steps: int
) -> tuple[tuple[float, ...], tuple[int, ...], tuple[float, ...], tuple[float, ...]]:
    """Time t_j (n_steps+1,), the profile step k_j used at step j (-1 past the profile's n steps), the
    gamma used at step j and gamma after step j (n_steps+1, from ``gamma0``, with gamma. from ``gamma_v0``),
    as :meth:`ModulatedDS.step` finds them (4.4-4.8)."""
    now, g, g_velocity = t0, gamma0, gamma_v0
    times, steps, used, gammas = [now], [], [], [g]
    for _ in range(n_steps):
        k = int(round(now / dt))
        if k < n:
            if version == "v1":
                g = float(gamma_v1(k, n))
                used.append(g)
                g_velocity = 0.0
            else:
                used.append(g)
                g, g_velocity = gamma_v2_step(g, g_velocity, tau, GAMMA_TIME_SCALE / n)
            steps.append(k)
        else:
            g, g_velocity = 0.0, 0.0
            used.append(0.0)
            steps.append(-1)
        now += dt
        times.append(now)
        gammas.append(g)
    return tuple(times), tuple(steps), tuple(used), tuple(gammas)


def _columns(ds: LoopDS, state: LoopState, goal: np.ndarray, steps: tuple[int, ...]) -> tuple:
    """Shape, start position/velocity and goal flattened over coordinates (C,), the modulation at each
    step (S, C) (0 past the profile) and the limits (lower, upper, mean, 1.52 / span) (C,) or None."""
    shape = np.shape(state.position)

    def flat(a: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(a, dtype=float), shape).ravel()

    p, v, g = flat(state.position), flat(state.velocity), flat(goal)
    index = np.array(steps, dtype=int)
    on = index >= 0
    modulation = np.zeros((len(steps), p.size))
    if ds.modulation is not None and np.any(on):
        rows = np.asarray(ds.modulation, dtype=float)[index[on]]  # (S', *shape or its trailing dims)
        rows = rows.reshape(len(rows), *(1,) * (len(shape) + 1 - rows.ndim), *rows.shape[1:])
        modulation[on] = np.broadcast_to(rows, (len(rows), *shape)).reshape(len(rows), -1)
    limits = None
    if ds.lower is not None and ds.upper is not None:
        lower, upper = flat(ds.lower), flat(ds.upper)
        limits = (lower, upper, 0.5 * (lower + upper), LIMIT_GAIN / (upper - lower))
    return shape, p, v, g, modulation, limits


def _run(
    ds: LoopDS, state: LoopState, goal: np.ndarray, steps: tuple[int, ...], used: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ModulatedDS.run` for all coordinates at once in the compiled loop (:func:`_loop`); returns
    position, velocity (S+1, *shape)."""
    shape, p0, v0, goal_, modulation, limits = _columns(ds, state, goal, steps)
    n_steps, size = len(steps), p0.size
    gamma = np.array(used)
    keep = 1.0 - gamma
    a = keep * (1.0 - ds.dt * ds.alpha)  # (4.1-4.3) folded: xi.^d = a xi.^r + b (xi^g - xi) + gamma xi.^m
    b = keep * (ds.dt * ds.alpha * ds.beta)
    modulation *= gamma[:, None]
    position, velocity = np.empty((n_steps + 1, size)), np.empty((n_steps + 1, size))
    position[0], velocity[0] = p0, v0
    if limits is None:
        upper = np.full(size, np.inf)
        lower, mean, gain, factor = -upper, np.zeros(size), np.zeros(size), np.ones(size)
    else:
        lower, upper, mean, gain = limits
        factor = joint_limit_factor(p0, lower, upper)  # The start may lie outside the limits.
    _loop()(a, b, modulation, goal_, lower, upper, mean, gain, factor, limits is not None, ds.dt, position,
            velocity)  # fmt: skip
    return position.reshape(n_steps + 1, *shape), velocity.reshape(n_steps + 1, *shape)


@lru_cache(maxsize=1)
def _loop() -> Callable[..., None]:
    """The step loop, compiled by numba (BSD-2-Clause; imported on first use, the machine code cached on
    disk): ``loop(a, b, weighted modulation, goal, lower, upper, mean, gain, factor, limited, dt, position,
    velocity)`` fills rows 1.. of position and velocity (S+1, C) from row 0, ``factor`` (C,) being L at
    the start."""
    import numba  # 0.3 s to import: only when the first rollout runs

    @numba.njit(cache=True)
    def loop(a, b, modulation, goal, lower, upper, mean, gain, factor, limited, dt, position, velocity):
        for j in range(len(a)):
            for c in range(len(goal)):
                p = position[j, c]
                if limited and j > 0:  # (4.10-4.11) at a position clipped inside the limits (4.9).
                    z = min(max((p - mean[c]) * gain[c], -LIMIT_CLIP), LIMIT_CLIP)
                    t = math.atanh(z)
                    t2 = t * t
                    t4 = t2 * t2
                    factor[c] = max(1.0 - t4 * t4 * t2, 0.0)
                v = factor[c] * (a[j] * velocity[j, c] + b[j] * (goal[c] - p) + modulation[j, c])
                velocity[j + 1, c] = v
                position[j + 1, c] = min(max(p + dt * v, lower[c]), upper[c])  # (4.9)

    return loop
