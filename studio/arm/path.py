"""Rolling a dynamical system along the simulated arm, with MuJoCo's own collision test (thesis 4.6, 5.3).

A rollout steps a DS from its current state (so a goal or an obstacle that moves changes the motion at once,
6.2) and moves the arm along: in joint space the state is theta; in Cartesian hand space the DS gives the hand
target, which damped-least-squares differential IK (:func:`studio.arm.posture.ik_step`) follows step by step
(joint limits and speed limits clipped). Collisions are tested by
:class:`studio.sim.arm_collision.ArmCollision` every ``check_every`` steps (default every step, 10 ms: at the
joint speed limits the hand moves at most about 2 cm a step, so a 4 mm box wall can be missed only at such
speeds); a system in contact stops where it was, as an obstacle blocks the arm. The problem's setup (world,
goal, start) is :mod:`studio.arm.setup`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from studio.arm.posture import ik_step
from studio.learn.dynamics import Context, DSState, Dynamics, ModulatedDS
from studio.sim.arm_collision import ArmCollision
from studio.sim.robot import Arm

BeforeStep = Callable[[int, DSState, Context, ArmCollision], None]
"""``before_step(k, state, context, collision)``: may move ``context.goal``, ``context.obstacles`` and the
collision world's objects (``collision.move``) before step k."""


@dataclass(frozen=True, eq=False)
class ArmPath:
    """N systems rolled out together over S steps.

    Attributes: ``t`` (S+1,) [s]; ``position``, ``velocity`` (S+1, N, d) DS states; ``joint_angles``
    (S+1, N, n) [rad]; ``hand_path`` (S+1, N, 3) [m]; ``collided`` (N,); ``contact``: first contact of each
    ("arm geom/other geom") or None.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    collided: np.ndarray
    contact: list[str | None]


def roll(
    dynamics: Dynamics,
    state: DSState,
    context: Context,
    n_steps: int,
    arm: Arm,
    collision: ArmCollision,
    *,
    joints0: np.ndarray,
    cartesian: bool,
    blocking: bool = True,
    check_every: int = 1,
    before_step: BeforeStep | None = None,
) -> ArmPath:
    """Step ``dynamics`` ``n_steps`` times from ``state`` (position (N, d)) and move the arm along.

    Parameters
    ----------
    joints0 : ndarray of shape (N, n)
        Initial joint angles (equal to ``state.position`` in joint space).
    cartesian : bool
        The state is the hand target [m], followed by :func:`ik_step`; else it is theta [rad].
    collision : ArmCollision
        Gives the hand positions (MuJoCo's hand site) and, with ``blocking``, the contact test every
        ``check_every`` steps (and at the last step): a system in contact stops there.
    before_step : callable, optional
        See :data:`BeforeStep`.
    """
    if isinstance(dynamics, ModulatedDS) and before_step is None:
        return _roll_free(dynamics, state, context.goal, n_steps, arm, collision, joints0, cartesian,
                          blocking, check_every)  # fmt: skip
    q = np.array(joints0, float)  # (N, n)
    n_systems = len(q)
    stopped = np.zeros(n_systems, bool)
    contact: list[str | None] = [None] * n_systems

    positions, velocities, angles = [state.position], [state.velocity], [q.copy()]
    hands = [np.array([collision.place(qi) for qi in q])]
    for k in range(n_steps):
        if before_step is not None:
            before_step(k, state, context, collision)
        candidate = dynamics.step(state, context)
        moved = np.array(candidate.position, float)
        speed = np.array(candidate.velocity, float)
        q_next, hand = q.copy(), hands[-1].copy()
        test = blocking and ((k + 1) % check_every == 0 or k == n_steps - 1)
        for i in np.flatnonzero(~stopped):
            q_i = ik_step(arm, q[i], moved[i], dynamics.dt) if cartesian else moved[i]
            hand_i = collision.place(q_i)
            contact[i] = collision.contact() if test else None
            if contact[i] is None:
                q_next[i], hand[i] = q_i, hand_i
            else:
                stopped[i] = True
        moved[stopped] = state.position[stopped]
        speed[stopped] = 0.0
        state = DSState(candidate.t, moved, speed, candidate.gamma, candidate.gamma_velocity)
        q = q_next
        positions.append(moved)
        velocities.append(speed)
        angles.append(q.copy())
        hands.append(hand)
    t = np.arange(n_steps + 1) * dynamics.dt
    return ArmPath(
        t,
        np.array(positions),
        np.array(velocities),
        np.array(angles),
        np.array(hands),
        stopped,
        contact,
    )


def _roll_free(
    ds: ModulatedDS,
    state: DSState,
    goal: np.ndarray,
    n_steps: int,
    arm: Arm,
    collision: ArmCollision,
    joints0: np.ndarray,
    cartesian: bool,
    blocking: bool,
    check_every: int,
) -> ArmPath:
    """:func:`roll` of a :class:`ModulatedDS` toward a fixed goal, equal to the step-by-step loop.

    The DS is integrated first (:meth:`ModulatedDS.run`: a system's motion does not depend on the others'
    contacts); then the systems' joints (the DS state, or :func:`ik_step` toward it) are swept through the
    collision test (:meth:`ArmCollision.sweep_batch`, or :meth:`ArmCollision.sweep` one system at a time in
    Cartesian space) and held from the first contact on.
    """
    free = ds.run(state, goal, n_steps)
    position, velocity = free.position, free.velocity  # (S+1, N, d)
    steps = np.arange(n_steps + 1)
    test = blocking & ((steps % check_every == 0) | (steps == n_steps)) & (steps > 0)
    if cartesian:
        angles, hands, firsts, contact = _sweep_following(ds, position, joints0, arm, collision, test)
    else:
        angles = position.copy()
        angles[0] = joints0
        hands, firsts, contact = collision.sweep_batch(angles, test)
    stopped = np.array([first is not None for first in firsts], dtype=bool)
    for i, first in enumerate(firsts):
        if first is not None:  # A contact at step `first`: the system stays where it was (4.6).
            for values in (position, angles, hands):
                values[first:, i] = values[first - 1, i]
            velocity[first:, i] = 0.0
    t = np.arange(n_steps + 1) * ds.dt
    return ArmPath(t, position, velocity, angles, hands, stopped, contact)


def _sweep_following(
    ds: ModulatedDS,
    position: np.ndarray,
    joints0: np.ndarray,
    arm: Arm,
    collision: ArmCollision,
    test: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, list[int | None], list[str | None]]:
    """The Cartesian sweep of :func:`_roll_free`: each system's joints follow its hand targets
    ``position`` (S+1, N, 3) by :func:`ik_step`, swept one system at a time. Returns the joint angles
    (S+1, N, n), the hands (S+1, N, 3), each system's first step in contact and that contact."""
    n_steps, n_systems = len(position) - 1, len(joints0)
    angles = np.empty((n_steps + 1, *np.shape(joints0)))
    angles[0] = joints0
    hands = np.empty((n_steps + 1, n_systems, 3))
    firsts: list[int | None] = [None] * n_systems
    contact: list[str | None] = [None] * n_systems
    for i in range(n_systems):
        hands[0, i] = collision.place(angles[0, i])
        rows = _follow(arm, angles[:, i], position[1:, i], ds.dt)
        swept, first, contact[i] = collision.sweep(rows, test[1:])
        hands[1:, i] = swept  # Rows from a contact on are not made: the hold of _roll_free replaces them.
        firsts[i] = None if first is None else first + 1
    return angles, hands, firsts, contact


def _follow(arm: Arm, angles: np.ndarray, targets: np.ndarray, dt: float) -> Iterator[np.ndarray]:
    """Joints that follow the hand ``targets`` (S, 3) by :func:`ik_step` from ``angles[0]``, written into
    ``angles`` (S+1, n) as they are yielded."""
    for k, target in enumerate(targets):
        angles[k + 1] = ik_step(arm, angles[k], target, dt)
        yield angles[k + 1]


@dataclass(frozen=True)
class BatchOfOne:
    """A single-system DS seen as a batch of one (position (1, d))."""

    inner: Any

    @property
    def dt(self) -> float:
        return self.inner.dt

    def step(self, state: DSState, context: Context) -> DSState:
        single = DSState(state.t, state.position[0], state.velocity[0], state.gamma, state.gamma_velocity)
        moved = self.inner.step(single, context)
        return DSState(moved.t, moved.position[None], moved.velocity[None], moved.gamma, moved.gamma_velocity)
