"""Rollouts of the learned DSs on the simulated arm and the studio's entry points (4.5-4.8, 5.2-5.3).

:class:`ArmReachingProblem` is the relearning problem of chapter 4 on the arm: the DS modulated by the
learned speed profile, rolled out by :func:`studio.arm.path.roll` with MuJoCo's collision test (kinematic,
fast) or played on the simulated arm (``physics=True``, :meth:`World.playback`, where the obstacle physically
blocks it). :func:`reproduce_ds` runs the methods "ds", "potential-field" and "learned-ds" without learning;
:func:`relearning_problem` builds the problem for :func:`studio.learn.improve.registry.run`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from studio.arm.ds_model import GoalFrameDS, GoalFrameField, attractor_trajectory, speed_policy
from studio.arm.path import ArmPath, BatchOfOne, BeforeStep, roll
from studio.arm.setup import GOAL_TOLERANCE, ArmSetup, arm_setup, obstacle_repulsors, reached
from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, ModulatedDS, Repulsor
from studio.learn.improve.base import Rollout
from studio.learn.improve.policy import GMRPolicy, ProfileRollouts
from studio.learn.improve.taguchi import speed_limit_bounds
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS
from studio.learn.rewards import reward
from studio.sim.arm_collision import borrowed_world
from studio.sim.scene import Scene

SPACES: tuple[str, ...] = ("joint", "cartesian")
METHODS: tuple[str, ...] = ("ds", "potential-field", "learned-ds")
TAU = 70.0
"""tau of gamma v2 (4.5-4.8). With the thesis's 35 the mean profile of few demonstrations carries the hand
about 1 cm below the goal before the DS takes over, into the box's wall (the hand ends 5 cm above a rim it
clears by 2.5 cm); 70, inside the thesis's [35, 170], hands over sooner."""
HAND_SPEED_LIMIT = 0.5
"""Bound of the hand-speed output means in Cartesian relearning [m/s]."""
ALPHAS = (0.4, 0.4, 0.2)
"""alpha_1..3 of the potential field (5.1): DS to the goal, moving attractor, repulsors."""
LEARNED_ATTRACT = 4.0
"""Spring to the goal [1/s^2] added to the learned DS (5.6-5.10), so it ends at the goal."""
N_STEPS = 400
"""Steps of 10 ms a rollout runs at least (4 s: the 3 s demonstrations, then 1 s of the DS alone)."""
RUN_ON = 100
"""Steps the DS runs on after a profile longer than N_STEPS - RUN_ON (slow demonstrations)."""


def rollout_steps(profile_steps: int) -> int:
    """Steps of a rollout whose speed profile has ``profile_steps`` steps: :data:`N_STEPS`, or the profile
    and :data:`RUN_ON` more when that is longer (4.4.1: the DS runs past T)."""
    return max(N_STEPS, profile_steps + RUN_ON)


@dataclass(frozen=True, eq=False)
class ArmReachingProblem(ProfileRollouts):
    """Reaching the goal with the DS modulated by the learned speed profile, on the simulated arm (4.3-4.8).

    A :class:`~studio.learn.improve.base.RelearningProblem` that is also exploring (eNAC, 4.12) and batched
    (Taguchi's rows, CMA-ES's population). Parameters are the output means of the speed GMM (K x d,
    component-major): joint speeds theta. [rad/s] (``space="joint"``, bounded by the joint speed limits,
    4.7.1) or hand speeds x. [m/s] (``space="cartesian"``, bounded by +-:data:`HAND_SPEED_LIMIT`). The reward
    is (4.14-4.15) in the problem's space against the first trial's profile; success is no contact and the
    hand over the box opening (:func:`reached`). A trial's trajectory is the hand path (S+1, 3).

    Attributes
    ----------
    setup : ArmSetup
    space : {"joint", "cartesian"}
    physics : bool
        Play each rollout on the simulated arm (:meth:`World.playback`) instead of the kinematic test.
    n_steps : int, optional
        Steps of 10 ms; the DS runs on after the T steps of the profile (4.4.1). None:
        :func:`rollout_steps` (at least :data:`N_STEPS`, and :data:`RUN_ON` past a longer profile).
    check_every : int
        Steps between kinematic collision tests.
    weights : (c1, c2, c3, c4)
        Of (4.14-4.15).
    tolerance : float
        d [rad or m] by which (4.15) finds T^g, the time the state first gets that close to the goal.
    tau : float
        Shape of gamma v2 (4.5-4.8), :data:`TAU`.

    With ``physics``, ``before_step`` (of :meth:`simulate`) changes the DS at once, but objects it moves
    stay where they were in the physics world.
    """

    setup: ArmSetup
    space: str = "joint"
    physics: bool = False
    n_steps: int | None = None
    check_every: int = 1
    weights: tuple[float, float, float, float] = (0.1, 1.0, 100.0, 1.0)
    tolerance: float = 0.02
    tau: float = TAU
    policy: GMRPolicy = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.space not in SPACES:
            raise InvalidInput(f"space: {self.space!r}, expected one of {SPACES}", field="space")
        if self.n_steps is None:
            object.__setattr__(self, "n_steps", rollout_steps(self.setup.model.n_steps))
        if self.n_steps < self.setup.model.n_steps:
            raise InvalidInput(
                f"n_steps: {self.n_steps}, expected >= the profile's {self.setup.model.n_steps}",
                field="n_steps",
            )
        if not 1 <= self.check_every <= self.n_steps:
            raise InvalidInput(
                f"check_every: {self.check_every}, expected 1..{self.n_steps}", field="check_every"
            )
        m = self.setup.model
        gmm = m.joint_speed if self.space == "joint" else m.hand_speed
        object.__setattr__(self, "policy", speed_policy(gmm, m.times))

    @property
    def start(self) -> np.ndarray:
        """xi_0: the start posture (joint) or its hand position (cartesian)."""
        q0 = self.setup.start_joints
        return q0 if self.space == "joint" else self.setup.arm.hand_position(q0)

    @property
    def goal(self) -> np.ndarray:
        """xi^g: the goal posture (joint) or the goal point (cartesian)."""
        return self.setup.goal_joints if self.space == "joint" else self.setup.goal_point

    def initial_parameters(self) -> np.ndarray:
        """The speed GMM's output means, flattened (K * d,)."""
        return self.policy.means0.ravel().copy()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """+-speed limits on every output mean (K * d,) (4.7.1)."""
        if self.space == "joint":
            return speed_limit_bounds(self.setup.arm.velocity_limit, len(self.policy.means0))
        upper = np.full(self.policy.n_parameters, HAND_SPEED_LIMIT)
        return -upper, upper

    def simulate(self, modulation: np.ndarray, before_step: BeforeStep | None = None) -> list[Rollout]:
        """Roll out the DS modulated by each of N profiles (T, N, d); one scored :class:`Rollout` each."""
        s, n = self.setup, modulation.shape[1]
        limits = (s.arm.lower, s.arm.upper) if self.space == "joint" else (None, None)
        ds = ModulatedDS(modulation, s.model.dt, tau=self.tau, lower=limits[0], upper=limits[1])
        state = ds.initial_state(np.tile(self.start, (n, 1)))
        path = roll(
            ds, state, Context(self.goal.copy()), self.n_steps, s.arm, s.collision,
            joints0=np.tile(s.start_joints, (n, 1)), cartesian=self.space == "cartesian",
            blocking=not self.physics, check_every=self.check_every, before_step=before_step,
        )  # fmt: skip
        return [self.score_path(path, i) for i in range(n)]

    def score_path(self, path: ArmPath, i: int) -> Rollout:
        """Score system ``i`` of ``path``; with ``physics``, after playing its joints on the simulated arm."""
        s = self.setup
        position, velocity, hand = path.position[:, i], path.velocity[:, i], path.hand_path[:, i]
        joints, collided, contact = path.joint_angles[:, i], bool(path.collided[i]), path.contact[i]
        if self.physics:
            played = s.world.playback(joints, s.model.dt)
            joints, hand, collided = played.joint_angles, played.hand_path, played.collided
            contact = "/".join(played.contacts[0][1:]) if played.contacts else None
            position = joints if self.space == "joint" else hand
            velocity = np.gradient(position, s.model.dt, axis=0)
        return score(path.t[: len(position)], position, velocity, hand, joints, collided, contact,
                     self.policy.profile0, self.goal, s, self.weights, self.tolerance)  # fmt: skip


def score(
    t: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    hand: np.ndarray,
    joints: np.ndarray,
    collided: bool,
    contact: str | None,
    first_velocity: np.ndarray,
    goal: np.ndarray,
    setup: ArmSetup,
    weights: tuple[float, float, float, float],
    tolerance: float,
) -> Rollout:
    """A :class:`Rollout` scored by (4.14-4.15) on the states ``position``/``velocity`` (the problem's space);
    success = no contact and :func:`reached` on the hand; ``info["reason"]`` says why it failed."""
    r = reward(t, position, velocity, first_velocity, goal, c=weights, tolerance=tolerance)
    distance = float(np.linalg.norm(hand[-1] - setup.goal_point))
    arrived = reached(hand[-1], setup.goal_point, setup.target)
    if collided:
        reason = f"contact {contact}"
    elif not arrived:
        reason = f"the hand ends {distance:.3f} m from the goal, not over the {setup.target.name}'s opening"
    else:
        reason = "reached"
    info = {"joint_angles": joints, "collided": collided, "contact": contact, "distance": distance,
            "reason": reason}  # fmt: skip
    return Rollout(r, not collided and arrived, hand, info)


@dataclass(frozen=True, eq=False)
class DSReproduction:
    """A reproduction by a DS on the simulated arm.

    Attributes: ``method``; ``t`` (T,) [s]; ``joint_angles`` (T, n) [rad]; ``hand_path`` (T, 3) [m];
    ``gripper`` (T,) hand command (0: open); ``success``; ``distance`` [m] from the hand's end to the goal
    point; ``collided``; ``contact`` (first contact or None); ``reward`` (4.14-4.15); ``reason``; and, for the
    studio's reproduction view, ``H`` = the fitness |reward| (4.40) standing in for the cost (3.29),
    ``H_per_frame`` (empty) and ``gamma`` (None).
    """

    method: str
    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    gripper: np.ndarray
    success: bool
    distance: float
    collided: bool
    contact: str | None
    reward: float
    reason: str
    H: float
    H_per_frame: dict[str, float] = field(default_factory=dict)
    gamma: float | None = None


def reproduce_ds(
    robot: str,
    arm: str,
    scene: Scene,
    demonstrations: Sequence[Any] | None = None,
    start: np.ndarray | None = None,
    method: str = "ds",
    *,
    goal: str | None = None,
    model: Any = None,
    seed: int = 0,
    physics: bool = False,
    n_steps: int | None = None,
    alphas: tuple[float, float, float] = ALPHAS,
    repulsors: Sequence[Repulsor] | None = None,
    before_step: BeforeStep | None = None,
) -> DSReproduction:
    """Reproduce the reaching task with a DS on the simulated arm, without learning.

    Parameters
    ----------
    method : {"ds", "potential-field", "learned-ds"}
        "ds": the joint-space VITE DS modulated by the GMR speed profile, gamma v2, limit factor L (4.3-4.11);
        "potential-field": the hand-space field (5.1) of the DS to the goal, the moving attractor on the
        two-frame GMR trajectory and a repulsor per obstacle (:func:`obstacle_repulsors`, or ``repulsors``);
        "learned-ds": the learned DS (5.6-5.10) in the goal's frame. Hand targets go to the joints by
        :func:`ik_step`.
    model : DSModel, TaskModel or dict, optional
        Fitted on ``demonstrations`` when None.
    seed : int
        Unused: reproductions are deterministic (kept for a uniform interface).
    physics : bool
        Play the joint trajectory on the simulated arm (:meth:`World.playback`) instead of the kinematic
        collision test (which stops the arm at a contact).
    before_step : callable, optional
        Moves the goal or the obstacles during the motion (:data:`BeforeStep`).

    A goal out of reach, or a contact, gives ``success=False`` with the ``reason``.
    """
    del seed  # Deterministic.
    if method not in METHODS:
        raise InvalidInput(f"method: {method!r}, expected one of {METHODS}", field="method")
    with borrowed_world(robot, arm, scene) as built:
        setup = arm_setup(robot, arm, scene, demonstrations, start, goal, model, built=built)
        outcome = _reproduction(setup, method, physics, n_steps, alphas, repulsors, before_step)
    info = outcome.info
    reason = info["reason"]
    if setup.goal_error > GOAL_TOLERANCE:
        reason = f"goal out of reach by {setup.goal_error:.3f} m; {reason}"
    t = np.arange(len(outcome.trajectory)) * setup.model.dt
    return DSReproduction(
        method, t, info["joint_angles"], outcome.trajectory, np.zeros(len(t)),
        outcome.success and setup.goal_error <= GOAL_TOLERANCE, info["distance"], info["collided"],
        info["contact"], outcome.reward, reason, abs(outcome.reward),
    )  # fmt: skip


def _reproduction(
    setup: ArmSetup,
    method: str,
    physics: bool,
    n_steps: int | None,
    alphas: tuple[float, float, float],
    repulsors: Sequence[Repulsor] | None,
    before_step: BeforeStep | None,
) -> Rollout:
    """The scored rollout of :func:`reproduce_ds` on ``setup``."""
    problem = ArmReachingProblem(setup, "joint" if method == "ds" else "cartesian", physics, n_steps)
    if method == "ds":
        outcome = problem.simulate(problem.policy.profile0[:, None, :], before_step)[0]
    else:
        x0 = problem.start
        if method == "potential-field":
            attractor, gain = attractor_trajectory(setup.model, x0, setup.goal_point)
            field_ds = PotentialFieldDS(attractor, weights=alphas, dt=setup.model.dt)
            ds: Any = GoalFrameField(field_ds, setup.goal_point.copy(), gain)
            obstacles = obstacle_repulsors(setup.world.scene) if repulsors is None else list(repulsors)
        else:
            ds = GoalFrameDS(LearnedDS(setup.model.learned, setup.model.dt, LEARNED_ATTRACT))
            obstacles = []
        state = DSState(0.0, x0[None], np.zeros((1, 3)), gamma=0.0)
        path = roll(
            BatchOfOne(ds), state, Context(setup.goal_point.copy(), obstacles), problem.n_steps, setup.arm,
            setup.collision, joints0=setup.start_joints[None], cartesian=True, blocking=not physics,
            before_step=before_step,
        )  # fmt: skip
        outcome = problem.score_path(path, 0)
    return outcome


def relearning_problem(
    robot: str,
    arm: str,
    scene: Scene,
    demonstrations: Sequence[Any] | None = None,
    start: np.ndarray | None = None,
    *,
    space: str = "joint",
    goal: str | None = None,
    physics: bool = False,
    model: Any = None,
    seed: int = 0,
    n_steps: int | None = None,
    check_every: int = 1,
) -> ArmReachingProblem:
    """The :class:`ArmReachingProblem` for :func:`studio.learn.improve.registry.run`.

    Raises :class:`InvalidInput` when the goal is out of reach (the closest IK posture stays more than
    :data:`GOAL_TOLERANCE` from the goal point), the start touches something, or obstacles enclose the goal.
    ``seed`` is unused (rollouts are deterministic; exploration draws from the ``rng`` that ``run`` passes).
    """
    del seed  # Deterministic.
    setup = arm_setup(robot, arm, scene, demonstrations, start, goal, model)
    if setup.goal_error > GOAL_TOLERANCE:
        raise InvalidInput(
            f"goal: out of reach, the closest hand position stays {setup.goal_error:.3f} m from "
            f"{np.round(setup.goal_point, 3).tolist()}",
            field="goal",
        )
    return ArmReachingProblem(setup, space, physics, n_steps, check_every)
