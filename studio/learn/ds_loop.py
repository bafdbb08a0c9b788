"""The whole-trajectory loop of :meth:`ModulatedDS.run`: n steps toward a fixed goal in one loop (4.1-4.11).

It does the floating-point operations of :meth:`ModulatedDS.step` in the same order, so its result equals
stepping one by one bit for bit. gamma (4.4-4.8) does not depend on the state, so its schedule is computed
once (and cached); each coordinate of the DS is independent of the others (4.1-4.3, 4.9-4.11), so a few
coordinates are stepped one at a time on Python floats, and more together on preallocated numpy arrays.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Protocol

import numpy as np

from studio.learn.modulation import (
    GAMMA_TIME_SCALE,
    gamma_v1,
    gamma_v2_step,
    joint_limit_factor,
    limit_weight,
)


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


FLOAT_LOOP_SIZE = 8
"""Up to this many coordinates (systems x dimensions), :func:`run_steps` steps Python floats."""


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
    steps_ = _run_floats if int(np.prod(np.shape(state.position))) <= FLOAT_LOOP_SIZE else _run_arrays
    position, velocity = steps_(ds, state, goal, steps, used)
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
    step (S, C) (0 past the profile) and the limits (C,) or None."""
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
        limits = (lower, upper, 0.5 * (lower + upper), upper - lower)
    return shape, p, v, g, modulation, limits


def _run_floats(
    ds: LoopDS, state: LoopState, goal: np.ndarray, steps: tuple[int, ...], used: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ModulatedDS.run` coordinate by coordinate on Python floats; returns position, velocity."""
    shape, p0, v0, goal_, modulation, limits = _columns(ds, state, goal, steps)
    factor0 = None if limits is None else joint_limit_factor(p0, limits[0], limits[1]).tolist()
    keep = [1.0 - u for u in used]
    modulated = [k >= 0 for k in steps]
    positions, velocities = [], []
    for c, (p, v, g) in enumerate(zip(p0.tolist(), v0.tolist(), goal_.tolist(), strict=True)):
        m = modulation[:, c].tolist()
        if limits is None:
            ps, vs = _free_coordinate(p, v, g, m, modulated, keep, used, ds.dt, ds.alpha, ds.beta)
        else:
            bounds = tuple(float(a[c]) for a in limits)
            ps, vs = _limited_coordinate(
                p, v, g, m, modulated, keep, used, ds.dt, ds.alpha, ds.beta, factor0[c], bounds
            )
        positions.append(ps)
        velocities.append(vs)
    n_rows = len(steps) + 1
    return (
        np.array(positions).T.reshape(n_rows, *shape),
        np.array(velocities).T.reshape(n_rows, *shape),
    )


def _free_coordinate(
    p: float, v: float, g: float, m: list[float], modulated: list[bool], keep: list[float],
    used: list[float], dt: float, alpha: float, beta: float,
) -> tuple[list[float], list[float]]:  # fmt: skip
    """One coordinate without limits: (4.1-4.3), (4.9)."""
    ps, vs = [p], [v]
    for on, keep_j, used_j, m_j in zip(modulated, keep, used, m, strict=True):
        if on:
            v = keep_j * (v + dt * (alpha * (beta * (g - p) - v))) + used_j * m_j
        else:
            v = v + dt * (alpha * (beta * (g - p) - v))
        p = p + dt * v
        ps.append(p)
        vs.append(v)
    return ps, vs


def _limited_coordinate(
    p: float, v: float, g: float, m: list[float], modulated: list[bool], keep: list[float],
    used: list[float], dt: float, alpha: float, beta: float, factor0: float,
    bounds: tuple[float, float, float, float],
) -> tuple[list[float], list[float]]:  # fmt: skip
    """One coordinate with the limit factor L (4.10-4.11) and the position clipped to the limits (4.9).
    The first step's factor is ``factor0`` (the start may lie outside the limits); later positions are
    clipped inside, where L is 1 - |arctanh(z)|^10 clipped at 0, z clipped as np.clip clips."""
    lo, hi, mean, span = bounds
    atanh = math.atanh
    ps, vs = [p], [v]
    factor = factor0
    for on, keep_j, used_j, m_j in zip(modulated, keep, used, m, strict=True):
        if on:
            v = keep_j * (v + dt * (alpha * (beta * (g - p) - v))) + used_j * m_j
        else:
            v = v + dt * (alpha * (beta * (g - p) - v))
        v = factor * v
        x = p + dt * v
        p = lo if x <= lo else hi if x >= hi else x
        ps.append(p)
        vs.append(v)
        z = 1.52 * (p - mean) / span  # L for the next step, at the clipped position
        z = -0.999 if z <= -0.999 else 0.999 if z >= 0.999 else z
        factor = 1.0 - abs(atanh(z)) ** 10
        factor = 0.0 if factor <= 0.0 else factor
    return ps, vs


def _run_arrays(
    ds: LoopDS, state: LoopState, goal: np.ndarray, steps: tuple[int, ...], used: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ModulatedDS.run` with numpy on preallocated arrays, for many coordinates; returns position,
    velocity."""
    shape, p0, v0, goal_, modulation, limits = _columns(ds, state, goal, steps)
    n_steps = len(steps)
    position, velocity = np.empty((n_steps + 1, p0.size)), np.empty((n_steps + 1, p0.size))
    position[0], velocity[0] = p0, v0
    dt, alpha, beta = ds.dt, ds.alpha, ds.beta
    acceleration, scratch, factor = np.empty(p0.size), np.empty(p0.size), np.empty(p0.size)
    add, subtract, multiply, maximum, minimum = np.add, np.subtract, np.multiply, np.maximum, np.minimum
    for j in range(n_steps):
        p, v, v_next, p_next = position[j], velocity[j], velocity[j + 1], position[j + 1]
        subtract(goal_, p, acceleration)  # (4.1): alpha (-v + beta (goal - p))
        multiply(beta, acceleration, acceleration)
        subtract(acceleration, v, acceleration)
        multiply(alpha, acceleration, acceleration)
        multiply(dt, acceleration, v_next)  # (4.2) with dt
        add(v, v_next, v_next)
        if steps[j] >= 0:
            multiply(1.0 - used[j], v_next, v_next)  # (4.3)
            multiply(used[j], modulation[j], scratch)
            add(v_next, scratch, v_next)
        if limits is not None:
            lower, upper, mean, span = limits
            if j == 0:  # Later positions are clipped to the limits, where "inside" holds.
                factor[...] = joint_limit_factor(p, lower, upper)
            else:  # (4.10-4.11)
                subtract(p, mean, scratch)
                multiply(1.52, scratch, scratch)
                np.divide(scratch, span, scratch)
                minimum(maximum(scratch, -0.999, out=scratch), 0.999, out=scratch)
                subtract(1.0, limit_weight(scratch), factor)
                maximum(factor, 0.0, out=factor)
            multiply(factor, v_next, v_next)
        multiply(dt, v_next, p_next)  # (4.9)
        add(p, p_next, p_next)
        if limits is not None:
            minimum(maximum(p_next, limits[0], out=p_next), limits[1], out=p_next)
    return position.reshape(n_steps + 1, *shape), velocity.reshape(n_steps + 1, *shape)
