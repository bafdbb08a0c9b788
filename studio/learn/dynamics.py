"""VITE-like dynamical system modulated by a GMR velocity profile (thesis 4.4, 4.4.1).

Every system is evaluated one step at a time from the current state and a :class:`Context` (goal, obstacles)
read at that step, so a goal or an obstacle that moves during execution changes the motion at once
(thesis 6.2).
The same code runs in joint space (chapter 4, [rad]) and in Cartesian hand space (chapter 5, [m]).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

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


@dataclass(frozen=True)
class Repulsor:
    """A Gaussian repulsor centred on an obstacle (5.5).

    Attributes
    ----------
    centre : ndarray of shape (d,)
        mu_R, the obstacle centre [m] or [rad].
    covariance : ndarray of shape (d, d)
        Sigma_R, the range of the repulsion.
    amplitude : float
        A_R, the amplitude of the acceleration.
    tangential : float, default=0
        Weight of a component orthogonal to the push, in the plane of push and velocity, which avoids the
        dead lock of (5.5) when the push is anti-parallel to the velocity (algorithms.md erratum 5.5).
    radius : float, default=0
        Radius of the obstacle body, used by collision tests; 0 means a point.
    """

    centre: np.ndarray
    covariance: np.ndarray
    amplitude: float
    tangential: float = 0.0
    radius: float = 0.0


@dataclass
class Context:
    """What a step reads from the world: the goal xi^g and the obstacles. Mutable, re-read at every step."""

    goal: np.ndarray
    obstacles: list[Repulsor] = field(default_factory=list)


@dataclass(frozen=True)
class DSState:
    """State of a dynamical system at time ``t`` [s].

    ``velocity`` is the robot's speed xi.^r (the command of the last step); ``gamma``/``gamma_velocity`` are
    the modulation weight of (4.5-4.8) and its rate (unused by systems without modulation).
    """

    t: float
    position: np.ndarray  # (d,)
    velocity: np.ndarray  # (d,)
    gamma: float = 1.0
    gamma_velocity: float = 0.0


class Dynamics(Protocol):
    """A dynamical system stepped from its current state: ``step(state, context) -> next state``.

    ``state.t`` [s] is the time; ``context`` is read at every step (goal, obstacles), so changing it between
    steps changes the motion at once.
    """

    dt: float

    def initial_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> DSState: ...

    def step(self, state: DSState, context: Context) -> DSState: ...


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`integrate`: time (N+1,), position (N+1, d), velocity (N+1, d), gamma (N+1,), and
    ``blocked`` (bool, or (N,) for N systems): whether the collision test stopped the system."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    gamma: np.ndarray
    blocked: np.ndarray


def vite_acceleration(
    position: np.ndarray, velocity: np.ndarray, goal: np.ndarray, alpha: float, beta: float
) -> np.ndarray:
    r"""Acceleration of the VITE-like DS (4.1), :math:`\ddot\xi = \alpha(-\dot\xi + \beta(\xi^g - \xi))`.

    ``alpha`` [1/s] and ``beta`` [1/s] play the derivative and proportional gains of a PD controller.
    """
    return alpha * (-velocity + beta * (goal - position))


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
    factor = 1.0 - np.abs(np.arctanh(z)) ** 10
    inside = (position >= lower) & (position <= upper)
    return np.where(inside, np.clip(factor, 0.0, 1.0), 0.0)


@dataclass(frozen=True)
class ModulatedDS:
    r"""The DS of (4.1-4.2) modulated by a velocity profile (4.3), with the joint-limit factor (4.9-4.11).

    One step: :math:`\ddot\xi = \alpha(-\dot\xi^r + \beta(\xi^g - \xi^r))`,
    :math:`\dot\xi = \dot\xi^r + \Delta t \ddot\xi` (4.2 with dt),
    :math:`\dot\xi^d = (1 - \gamma)\dot\xi + \gamma \dot\xi^m` (4.3),
    :math:`\xi^d \leftarrow \xi^d + L \dot\xi^d \Delta t` (4.9).
    After the T steps of the profile the DS runs alone.

    Parameters
    ----------
    modulation : ndarray of shape (T, d) or (T, N, d), optional
        The desired speed xi.^m at each step (GMR output, or the noisy xi.^r of exploration), or one per
        system for N systems stepped together. None: no modulation.
    dt : float, default=0.01
        Time step [s].
    alpha, beta : float, default=10, 2.5
        Gains of (4.1) [1/s]; beta = alpha / 4 is critically damped.
    gamma : {"v2", "v1"}, default="v2"
        Modulation weight: version 1 (4.4) or the second-order system (4.5-4.8).
    tau : float, default=35
        Shape of gamma version 2, in [35, 170].
    lower, upper : ndarray of shape (d,), optional
        Limits for the factor L (4.10); None: no limit factor. The Euler step may overshoot a limit, where L
        would then be 0 for ever; the position is clipped to the limits instead.
    """

    modulation: np.ndarray | None = None
    dt: float = 0.01
    alpha: float = 10.0
    beta: float = 2.5
    gamma: str = "v2"
    tau: float = 35.0
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    def __post_init__(self) -> None:
        check_tau(self.tau)
        if self.gamma not in ("v1", "v2"):
            raise InvalidInput(f"gamma must be 'v1' or 'v2', got {self.gamma!r}", field="gamma")
        if not self.dt > 0:
            raise InvalidInput(f"dt must be > 0 [s], got {self.dt!r}", field="dt")

    def initial_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> DSState:
        """State at t = 0, at rest unless ``velocity`` is given; gamma(0) = 1 (4.8)."""
        position = np.asarray(position, dtype=float)
        velocity = np.zeros_like(position) if velocity is None else np.asarray(velocity, dtype=float)
        return DSState(0.0, position, velocity)

    def step(self, state: DSState, context: Context) -> DSState:
        """Advance one step of ``dt`` from ``state`` towards ``context.goal``."""
        acceleration = vite_acceleration(state.position, state.velocity, context.goal, self.alpha, self.beta)
        velocity = state.velocity + self.dt * acceleration  # (4.2) with dt
        k = int(round(state.t / self.dt))
        gamma, gamma_velocity = 0.0, 0.0
        if self.modulation is not None and k < len(self.modulation):
            n = len(self.modulation)
            if self.gamma == "v1":
                gamma = float(gamma_v1(k, n))
            else:
                gamma, gamma_velocity = state.gamma, state.gamma_velocity
            velocity = (1.0 - gamma) * velocity + gamma * self.modulation[k]  # (4.3)
            if self.gamma == "v2":
                gamma, gamma_velocity = gamma_v2_step(gamma, gamma_velocity, self.tau, GAMMA_TIME_SCALE / n)
        limited = self.lower is not None and self.upper is not None
        if limited:
            velocity = joint_limit_factor(state.position, self.lower, self.upper) * velocity  # (4.10)
        position = state.position + self.dt * velocity  # (4.9)
        if limited:
            position = np.clip(position, self.lower, self.upper)
        return DSState(state.t + self.dt, position, velocity, gamma, gamma_velocity)

    def run(self, state: DSState, goal: np.ndarray, n_steps: int) -> Trajectory:
        """``n_steps`` of :meth:`step` toward a fixed ``goal`` in one loop, with no collision test.

        The same floating-point operations as :meth:`step` (the result equals stepping one by one, bit for
        bit), on Python floats for a few coordinates and on preallocated arrays for more; ``blocked`` is all
        False. For the rollouts that read no moving goal or obstacle (4.3-4.11).
        """
        if n_steps < 1:
            raise InvalidInput(f"n_steps must be >= 1, got {n_steps!r}", field="n_steps")
        shape, goal = np.shape(state.position), np.asarray(goal, dtype=float)
        shapes = [np.shape(state.velocity), goal.shape]
        if self.modulation is not None:
            shapes.append(np.shape(self.modulation)[1:])
        if np.broadcast_shapes(shape, *shapes) != shape:  # The state grows to the modulation's shape.
            return integrate(self, state, Context(goal), n_steps)
        t, gamma = np.empty(n_steps + 1), np.empty(n_steps + 1)
        steps = _run_floats if int(np.prod(shape)) <= FLOAT_LOOP_SIZE else _run_arrays
        position, velocity = steps(self, state, goal, n_steps, t, gamma)
        return Trajectory(t, position, velocity, gamma, np.zeros(shape[:-1], dtype=bool))


FLOAT_LOOP_SIZE = 8
"""Up to this many coordinates (systems x dimensions), :meth:`ModulatedDS.run` steps Python floats."""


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


def integrate(
    dynamics: Dynamics,
    state: DSState,
    context: Context,
    n_steps: int,
    *,
    before_step: Callable[[DSState, Context], None] | None = None,
    blocked: Callable[[np.ndarray], bool] | None = None,
) -> Trajectory:
    """Run ``n_steps`` steps of ``dynamics`` from ``state`` and return the trajectory.

    Parameters
    ----------
    before_step : callable, optional
        Called with (state, context) before each step; it may move ``context.goal`` or the obstacles, and the
        next step follows at once.
    blocked : callable, optional
        Collision test ``blocked(position (..., d)) -> bool (...)``: a system whose next position is blocked
        stops where it is (an obstacle blocks the arm) for the remaining steps.

    ``state`` may hold N systems stepped together (position and velocity of shape (N, d)); the trajectory's
    arrays are then (N+1, N, d).
    """
    if n_steps < 1:
        raise InvalidInput(f"n_steps must be >= 1, got {n_steps!r}", field="n_steps")
    states: list[DSState] = [state]
    stopped = np.zeros(np.shape(state.position)[:-1], dtype=bool)  # () or (N,)
    for _ in range(n_steps):
        if before_step is not None:
            before_step(state, context)
        candidate = dynamics.step(state, context)
        if blocked is not None:
            stopped = stopped | blocked(candidate.position)
            if np.any(stopped):
                candidate = replace(
                    candidate,
                    position=np.where(stopped[..., None], state.position, candidate.position),
                    velocity=np.where(stopped[..., None], 0.0, candidate.velocity),
                )
        state = candidate
        states.append(state)
    return _stack(states, stopped)


def _stack(states: Sequence[DSState], blocked: np.ndarray) -> Trajectory:
    return Trajectory(
        t=np.array([s.t for s in states]),
        position=np.array([s.position for s in states]),
        velocity=np.array([s.velocity for s in states]),
        gamma=np.array([s.gamma for s in states]),
        blocked=blocked,
    )
