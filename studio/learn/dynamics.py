"""VITE-like dynamical system modulated by a GMR velocity profile (thesis 4.4, 4.4.1).

Every system is evaluated one step at a time from the current state and a :class:`Context` (goal, obstacles)
read at that step, so a goal or an obstacle that moves during execution changes the motion at once
(thesis 6.2).
The same code runs in joint space (chapter 4, [rad]) and in Cartesian hand space (chapter 5, [m]).
gamma(t) and the joint-limit factor L are in :mod:`studio.learn.modulation`; the whole-trajectory loop of
:meth:`ModulatedDS.run` is in :mod:`studio.learn.ds_loop`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.ds_loop import run_steps
from studio.learn.modulation import GAMMA_TIME_SCALE, check_tau, gamma_v1, gamma_v2_step, joint_limit_factor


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

        All systems and coordinates are stepped at once as arrays (:func:`studio.learn.ds_loop.run_steps`);
        the result equals stepping one by one to rounding (1e-12); ``blocked`` is all False. For the
        rollouts that read no moving goal or obstacle (4.3-4.11).
        """
        if n_steps < 1:
            raise InvalidInput(f"n_steps must be >= 1, got {n_steps!r}", field="n_steps")
        shape, goal = np.shape(state.position), np.asarray(goal, dtype=float)
        shapes = [np.shape(state.velocity), goal.shape]
        if self.modulation is not None:
            shapes.append(np.shape(self.modulation)[1:])
        if np.broadcast_shapes(shape, *shapes) != shape:  # The state grows to the modulation's shape.
            return integrate(self, state, Context(goal), n_steps)
        t, position, velocity, gamma = run_steps(self, state, goal, n_steps)
        return Trajectory(t, position, velocity, gamma, np.zeros(shape[:-1], dtype=bool))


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
