"""Rolling a dynamical system along the simulated arm, with MuJoCo's own collision test (thesis 4.6, 5.3).

A rollout steps a DS from its current state (so a goal or an obstacle that moves changes the motion at once,
6.2) and moves the arm along: in joint space the state is theta; in Cartesian hand space the DS gives the hand
target, which damped-least-squares differential IK on :class:`studio.sim.robot.Arm` follows step by step
(joint
limits and speed limits clipped). Collisions are tested by :class:`studio.sim.arm_collision.ArmCollision`
every
``check_every`` steps (default every step, 10 ms: at the joint speed limits the hand moves at most about 2 cm
a step, so a 4 mm box wall can be missed only at such speeds); a system in contact stops where it was, as an
obstacle blocks the arm.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel, as_ds_model
from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, Dynamics, ModulatedDS, Repulsor
from studio.sim.arm_collision import ArmCollision
from studio.sim.robot import Arm
from studio.sim.scene import Scene, SceneObject
from studio.sim.world import World

IK_DAMPING = 0.02
"""Damping lambda of the least-squares IK [m] (as the kinesthetic world's)."""
_IK_REGULARISER = IK_DAMPING**2 * np.eye(3)
GOAL_LIFT = 0.01
"""The goal point is this much above the demonstrations' mean final hand point [m]: they end 2-6 mm clear of
the box's wall, less than the played arm's sag."""
GOAL_TOLERANCE = 0.02
"""d of the success test |x_T - x^g| < d for goals that are not boxes [m]."""
ENTRY_MARGIN = 0.01
"""The hand must end this far inside the box's footprint [m] (box-entry test)."""
ENTRY_HEIGHT = 0.08
"""... and at most this high above the rim [m]."""
REPULSOR_MARGIN = 0.04
"""Sigma_R of an obstacle's repulsor: diag((half size + margin)^2) [m]."""
REPULSOR_AMPLITUDE = 0.2
"""A_R of each repulsor (5.5) [m^4/s^2, the Gaussian density being in 1/m^3]."""
BeforeStep = Callable[[int, DSState, Context, ArmCollision], None]
"""``before_step(k, state, context, collision)``: may move ``context.goal``, ``context.obstacles`` and the
collision world's objects (``collision.move``) before step k."""


def ik_step(arm: Arm, q: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
    """One damped-least-squares step of the joints ``q`` (n,) toward the hand ``target`` (3,) [m].

    dq = J^T (J J^T + lambda^2 I)^-1 (x* - x(q)), scaled so |dq_i| <= velocity_limit_i dt, then clipped to the
    joint limits (3.3 with damping).
    """
    x, J = arm.forward(q)
    dq = J.T @ np.linalg.solve(J @ J.T + _IK_REGULARISER, target - x)
    dq /= max(1.0, float(np.max(np.abs(dq) / (arm.velocity_limit * dt))))
    return np.clip(q + dq, arm.lower, arm.upper)


def goal_posture(
    arm: Arm, point: np.ndarray, seed: np.ndarray, iterations: int = 200
) -> tuple[np.ndarray, float]:
    """Joint angles that put the hand at ``point`` [m] by damped least squares from ``seed`` (n,).

    Returns the posture and the distance [m] its hand stays from ``point`` (> 0 when out of reach).
    """
    q = np.clip(np.asarray(seed, float), arm.lower, arm.upper)
    for _ in range(iterations):
        x, J = arm.forward(q)
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), point - x), arm.lower, arm.upper)
    return q, float(np.linalg.norm(arm.hand_position(q) - point))


_GOAL_POSTURES: OrderedDict[tuple, tuple[np.ndarray, float]] = OrderedDict()
_GOAL_POSTURES_LOCK = threading.Lock()
GOAL_POSTURES_KEPT = 64
"""Goal postures :func:`arm_setup` remembers (a re-plan after an obstacle moved keeps the goal)."""


def _remembered_goal_posture(arm: Arm, point: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, float]:
    """:func:`goal_posture` of ``arm`` (a robot's cached arm), remembered per exact point and seed."""
    key = (arm.robot, arm.side, np.asarray(point, float).tobytes(), np.asarray(seed, float).tobytes())
    with _GOAL_POSTURES_LOCK:
        found = _GOAL_POSTURES.get(key)
        if found is not None:
            _GOAL_POSTURES.move_to_end(key)
    if found is None:
        found = goal_posture(arm, point, seed)
        with _GOAL_POSTURES_LOCK:
            _GOAL_POSTURES[key] = found
            while len(_GOAL_POSTURES) > GOAL_POSTURES_KEPT:
                _GOAL_POSTURES.popitem(last=False)
    return found[0].copy(), found[1]


def reached(hand: np.ndarray, goal: np.ndarray, target: SceneObject | None) -> bool:
    """The task-success test on the final hand position (3,) [m].

    A box is reached from above when the hand ends over its opening, :data:`ENTRY_MARGIN` inside the
    footprint, between the rim and :data:`ENTRY_HEIGHT` above it (box-entry test); any other goal when
    |x_T - x^g| < :data:`GOAL_TOLERANCE` (4.5.5).
    """
    if target is not None and target.kind == "box":
        half = target.half_size
        rim = target.position[2] + half[2]
        inside = np.all(np.abs(hand[:2] - target.position[:2]) <= half[:2] - ENTRY_MARGIN)
        return bool(inside and rim < hand[2] < rim + ENTRY_HEIGHT)
    return bool(np.linalg.norm(hand - goal) < GOAL_TOLERANCE)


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
    contacts); then each system's joints (the DS state, or :func:`ik_step` toward it) are swept through
    the collision test (:meth:`ArmCollision.sweep`) and held from the first contact on.
    """
    free = ds.run(state, goal, n_steps)
    position, velocity = free.position, free.velocity  # (S+1, N, d)
    n_systems = len(joints0)
    angles = np.empty((n_steps + 1, *np.shape(joints0)))
    angles[0] = joints0
    if not cartesian:
        angles[1:] = position[1:]
    hands = np.empty((n_steps + 1, n_systems, 3))
    steps = np.arange(1, n_steps + 1)
    test = (blocking & ((steps % check_every == 0) | (steps == n_steps))).tolist()
    stopped = np.zeros(n_systems, bool)
    contact: list[str | None] = [None] * n_systems
    for i in range(n_systems):
        hands[0, i] = collision.place(angles[0, i])
        rows = _follow(arm, angles[:, i], position[1:, i], ds.dt) if cartesian else angles[1:, i]
        swept, first, contact[i] = collision.sweep(rows, test)
        if first is None:
            hands[1:, i] = swept
            continue
        stopped[i] = True  # A contact at step `first`: the system stays where it was (4.6).
        hands[1 : first + 1, i] = swept[:first]
        hands[first + 1 :, i] = hands[first, i]
        position[first + 1 :, i] = position[first, i]
        angles[first + 1 :, i] = angles[first, i]
        velocity[first + 1 :, i] = 0.0
    t = np.arange(n_steps + 1) * ds.dt
    return ArmPath(t, position, velocity, angles, hands, stopped, contact)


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


def obstacle_repulsors(scene: Scene) -> list[Repulsor]:
    """One Gaussian repulsor (5.5) per obstacle of ``scene``, centred on it, Sigma_R from its size."""
    return [
        Repulsor(
            o.position.copy(), np.diag((o.half_size + REPULSOR_MARGIN) ** 2), REPULSOR_AMPLITUDE, 0.0,
            float(np.linalg.norm(o.half_size)),
        )
        for o in scene
        if o.kind == "obstacle"
    ]  # fmt: skip


@dataclass(frozen=True, eq=False)
class ArmSetup:
    """What every rollout of one reaching problem shares, resolved and checked once.

    Attributes: ``world`` (its own :class:`World`, also used for physics playback), ``arm``, ``collision``
    (a private MjData), ``model`` (:class:`~studio.arm.ds_model.DSModel`), ``target`` (the goal object),
    ``goal_point`` (3,) [m], ``goal_joints`` (n,) [rad] (IK of the goal point), ``goal_error`` [m] (how far
    that IK ends from it), ``start_joints`` (n,) [rad].
    """

    world: World
    arm: Arm
    collision: ArmCollision
    model: DSModel
    target: SceneObject
    goal_point: np.ndarray
    goal_joints: np.ndarray
    goal_error: float
    start_joints: np.ndarray


def arm_setup(
    robot: str,
    arm: str,
    scene: Scene,
    demonstrations: Sequence[Any] | None,
    start: np.ndarray | None,
    goal: str | None,
    model: Any,
    *,
    built: tuple[World, ArmCollision] | None = None,
) -> ArmSetup:
    """Build the world, the model and the goal of a reaching problem, or raise :class:`InvalidInput`.

    ``goal`` names the goal object (default: the model's, "box" for the box task). ``start`` is the initial
    joint posture (n,) or None for the demonstrations' mean start. Raises when the start is outside the joint
    limits or touches an object or the table, when the goal object is missing, and when the goal posture
    touches an obstacle (obstacles enclose the goal). ``built`` is the world and collision test to use
    instead of new ones (:func:`studio.sim.arm_collision.borrowed_world` of the same robot, arm and scene).
    """
    world = World(robot, arm, scene) if built is None else built[0]
    ds_model = as_ds_model(model, demonstrations, goal or "box")
    name = goal or ds_model.goal
    if name not in world.scene:
        raise InvalidInput(f"goal: object {name!r} not in the scene {list(world.scene.names)}", field="goal")
    target = world.scene[name]
    the_arm = world.arm
    if start is None:
        q0 = np.clip(ds_model.start_posture, the_arm.lower, the_arm.upper)
    else:
        q0 = np.asarray(start, float)
        if q0.shape != (the_arm.n,) or not np.all(np.isfinite(q0)):
            raise InvalidInput(
                f"start: {the_arm.n} finite joint angles [rad], got {q0.tolist()}", field="start"
            )
        if np.any(q0 < the_arm.lower - 1e-9) or np.any(q0 > the_arm.upper + 1e-9):
            raise InvalidInput(
                f"start: {np.round(q0, 3).tolist()} outside the joint limits "
                f"[{np.round(the_arm.lower, 3).tolist()}, {np.round(the_arm.upper, 3).tolist()}] rad",
                field="start",
            )
    collision = ArmCollision(world) if built is None else built[1]
    touching = collision.contact_at(q0)
    if touching is not None:
        raise InvalidInput(f"start: the arm touches {touching} at the start posture", field="start")
    point = target.position + ds_model.goal_offset + np.array([0.0, 0.0, GOAL_LIFT])
    q_goal, error = _remembered_goal_posture(the_arm, point, ds_model.end_posture)
    touching = collision.contact_at(q_goal)
    if touching is not None and error < GOAL_TOLERANCE:
        raise InvalidInput(
            f"goal: the arm touches {touching} at the goal posture (obstacles enclose the goal)", field="goal"
        )
    return ArmSetup(world, the_arm, collision, ds_model, target, point, q_goal, error, q0)
