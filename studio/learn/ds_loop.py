"""The whole-trajectory loop of :meth:`ModulatedDS.run`: n steps toward a fixed goal in one loop (4.1-4.11).

It does the floating-point operations of :meth:`ModulatedDS.step` in the same order, so its result equals
stepping one by one bit for bit: on lists of Python floats for a few coordinates, on preallocated numpy
arrays for more.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from studio.learn.modulation import GAMMA_TIME_SCALE, gamma_v1, gamma_v2_step, joint_limit_factor

if TYPE_CHECKING:
    from studio.learn.dynamics import DSState, ModulatedDS

FLOAT_LOOP_SIZE = 8
"""Up to this many coordinates (systems x dimensions), :func:`run_steps` steps Python floats."""


def run_steps(
    ds: ModulatedDS, state: DSState, goal: np.ndarray, n_steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``n_steps`` of ``ds`` from ``state`` toward ``goal`` (broadcast to the state's shape).

    Returns t (n_steps+1,), position and velocity (n_steps+1, *shape) and gamma (n_steps+1,).
    """
    t, gamma = np.empty(n_steps + 1), np.empty(n_steps + 1)
    steps = _run_floats if int(np.prod(np.shape(state.position))) <= FLOAT_LOOP_SIZE else _run_arrays
    position, velocity = steps(ds, state, goal, n_steps, t, gamma)
    return t, position, velocity, gamma


def _gamma_at(ds: ModulatedDS, k: int, n: int, g: float, g_velocity: float) -> tuple[float, float, float]:
    """gamma used at step ``k`` of a modulation of ``n`` steps, and gamma, gamma. after it (4.4-4.8)."""
    if ds.gamma == "v1":
        g = float(gamma_v1(k, n))
        return g, g, 0.0
    return (g, *gamma_v2_step(g, g_velocity, ds.tau, GAMMA_TIME_SCALE / n))


def _run_floats(
    ds: ModulatedDS, state: DSState, goal: np.ndarray, n_steps: int, t: np.ndarray, gamma: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ModulatedDS.run` on lists of Python floats; arctanh and the power stay numpy's (the same
    SIMD functions as :meth:`ModulatedDS.step`). Fills ``t`` and ``gamma``, returns position, velocity."""
    shape = np.shape(state.position)

    def flat(a: np.ndarray) -> list[float]:
        return np.broadcast_to(np.asarray(a, dtype=float), shape).ravel().tolist()

    p, v, goal_ = flat(state.position), flat(state.velocity), flat(goal)
    modulation, n = ds.modulation, 0 if ds.modulation is None else len(ds.modulation)
    if n:
        modulation = np.broadcast_to(modulation, (n, *shape)).reshape(n, -1).tolist()
    limited = ds.lower is not None and ds.upper is not None
    if limited:
        lower, upper = np.broadcast_to(ds.lower, shape), np.broadcast_to(ds.upper, shape)
        mean, span = flat(0.5 * (lower + upper)), flat(upper - lower)
        bounds = list(zip(flat(lower), flat(upper), strict=True))
    dt, alpha, beta = ds.dt, ds.alpha, ds.beta
    positions, velocities = [p], [v]
    now, g, g_velocity = state.t, state.gamma, state.gamma_velocity
    times, gammas = [now], [g]
    arctanh, absolute, array = np.arctanh, np.absolute, np.array
    for j in range(n_steps):
        k = int(round(now / dt))
        if k < n:  # (4.1-4.3)
            used, g, g_velocity = _gamma_at(ds, k, n, g, g_velocity)
            keep = 1.0 - used
            v = [
                keep * (vi + dt * (alpha * (beta * (gi - pi) - vi))) + used * mi
                for pi, vi, gi, mi in zip(p, v, goal_, modulation[k], strict=True)
            ]
        else:  # (4.1-4.2)
            g, g_velocity = 0.0, 0.0
            v = [vi + dt * (alpha * (beta * (gi - pi) - vi)) for pi, vi, gi in zip(p, v, goal_, strict=True)]
        if limited:
            if j == 0:  # Later positions are clipped to the limits, where "inside" holds.
                factor = joint_limit_factor(np.reshape(p, shape), lower, upper).ravel().tolist()
                v = [fi * vi for fi, vi in zip(factor, v, strict=True)]
            else:  # (4.10-4.11), clipped as np.clip clips
                z = [
                    -0.999 if (zi := 1.52 * (pi - mi) / si) <= -0.999 else 0.999 if zi >= 0.999 else zi
                    for pi, mi, si in zip(p, mean, span, strict=True)
                ]
                w = (absolute(arctanh(array(z))) ** 10).tolist()
                v = [(0.0 if (fi := 1.0 - wi) <= 0.0 else fi) * vi for wi, vi in zip(w, v, strict=True)]
            p = [
                lo if (x := pi + dt * vi) <= lo else hi if x >= hi else x  # (4.9)
                for pi, vi, (lo, hi) in zip(p, v, bounds, strict=True)
            ]
        else:
            p = [pi + dt * vi for pi, vi in zip(p, v, strict=True)]  # (4.9)
        now += dt
        times.append(now)
        gammas.append(g)
        positions.append(p)
        velocities.append(v)
    t[:], gamma[:] = times, gammas
    return (np.reshape(positions, (n_steps + 1, *shape)), np.reshape(velocities, (n_steps + 1, *shape)))


def _run_arrays(
    ds: ModulatedDS, state: DSState, goal: np.ndarray, n_steps: int, t: np.ndarray, gamma: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ModulatedDS.run` with numpy on preallocated arrays, for many coordinates. Fills ``t`` and
    ``gamma``, returns position, velocity."""
    shape = np.shape(state.position)
    position, velocity = np.empty((n_steps + 1, *shape)), np.empty((n_steps + 1, *shape))
    position[0], velocity[0] = state.position, state.velocity
    modulation, n = ds.modulation, 0 if ds.modulation is None else len(ds.modulation)
    limited = ds.lower is not None and ds.upper is not None
    if limited:
        lower, upper = np.asarray(ds.lower, dtype=float), np.asarray(ds.upper, dtype=float)
        mean, span = 0.5 * (lower + upper), upper - lower
    dt, alpha, beta = ds.dt, ds.alpha, ds.beta
    now, g, g_velocity = state.t, state.gamma, state.gamma_velocity
    t[0], gamma[0] = now, g
    acceleration, scratch, factor = np.empty(shape), np.empty(shape), np.empty(shape)
    add, subtract, multiply, maximum, minimum = np.add, np.subtract, np.multiply, np.maximum, np.minimum
    for j in range(n_steps):
        p, v, v_next, p_next = position[j], velocity[j], velocity[j + 1], position[j + 1]
        subtract(goal, p, acceleration)  # (4.1): alpha (-v + beta (goal - p))
        multiply(beta, acceleration, acceleration)
        subtract(acceleration, v, acceleration)
        multiply(alpha, acceleration, acceleration)
        multiply(dt, acceleration, v_next)  # (4.2) with dt
        add(v, v_next, v_next)
        k = int(round(now / dt))
        if k < n:
            used, g, g_velocity = _gamma_at(ds, k, n, g, g_velocity)
            multiply(1.0 - used, v_next, v_next)  # (4.3)
            multiply(used, modulation[k], scratch)
            add(v_next, scratch, v_next)
        else:
            g, g_velocity = 0.0, 0.0
        if limited:
            if j == 0:  # Later positions are clipped to the limits, where "inside" holds.
                factor[...] = joint_limit_factor(p, lower, upper)
            else:  # (4.10-4.11)
                subtract(p, mean, scratch)
                multiply(1.52, scratch, scratch)
                np.divide(scratch, span, scratch)
                minimum(maximum(scratch, -0.999, out=scratch), 0.999, out=scratch)
                np.arctanh(scratch, factor)
                np.absolute(factor, factor)
                np.power(factor, 10.0, scratch)
                subtract(1.0, scratch, factor)
                maximum(factor, 0.0, out=factor)
            multiply(factor, v_next, v_next)
        multiply(dt, v_next, p_next)  # (4.9)
        add(p, p_next, p_next)
        if limited:
            minimum(maximum(p_next, lower, out=p_next), upper, out=p_next)
        now += dt
        t[j + 1], gamma[j + 1] = now, g
    return position, velocity
