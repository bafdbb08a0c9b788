"""The relearning problem of chapter 4 on the simulated arm: reaching the box with the modulated DS (4.3-4.8).

:class:`ArmReachingProblem` rolls out the DS modulated by the learned speed profile with
:func:`studio.arm.path.roll` and MuJoCo's collision test (kinematic, fast), or plays it on the simulated arm
(``physics=True``, :meth:`World.playback_batch`, where the obstacle physically blocks it); :func:`score`
scores a rollout by (4.14-4.15) and the box task's success.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from studio.arm.ds_model import speed_policy
from studio.arm.path import ArmPath, BeforeStep, roll
from studio.arm.setup import ENTRY_HEIGHT, ENTRY_MARGIN, GOAL_TOLERANCE, ArmSetup, reached
from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, ModulatedDS
from studio.learn.improve.base import Rollout
from studio.learn.improve.policy import GMRPolicy, ProfileRollouts
from studio.learn.improve.taguchi import speed_limit_bounds
from studio.learn.rewards import reward, reward_batch

if TYPE_CHECKING:
    from studio.sim.playback import Playback

SPACES: tuple[str, ...] = ("joint", "cartesian")
TAU = 70.0
"""tau of gamma v2 (4.5-4.8). With the thesis's 35 the mean profile of few demonstrations carries the hand
about 1 cm below the goal before the DS takes over, into the box's wall (the hand ends 5 cm above a rim it
clears by 2.5 cm); 70, inside the thesis's [35, 170], hands over sooner."""
HAND_SPEED_LIMIT = 0.5
"""Bound of the hand-speed output means in Cartesian relearning [m/s]."""
N_STEPS = 400
"""Steps of 10 ms a rollout runs at least (4 s: the 3 s demonstrations, then 1 s of the DS alone)."""
RUN_ON = 100
"""Steps the DS runs on after a profile longer than N_STEPS - RUN_ON (slow demonstrations)."""
REWARD_THRESHOLD = -35.0
"""R_t of (4.35) for the box task, set empirically like the thesis's: successful reaches score about -11 to
-30 by (4.14-4.15), blocked ones below -60."""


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
        Play each rollout on the simulated arm (:meth:`World.playback_batch`) instead of the kinematic test.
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
    reward_threshold : float
        R_t of (4.35) for this task, :data:`REWARD_THRESHOLD` (the default of the "threshold" stop).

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
    reward_threshold: float = REWARD_THRESHOLD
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
        if self.physics:
            played = s.world.playback_batch([path.joint_angles[:, i] for i in range(n)], s.model.dt)
            return [self.score_path(path, i, p) for i, p in enumerate(played)]
        return score_batch(path, self.policy.profile0, self.goal, s, self.weights, self.tolerance)

    def score_path(self, path: ArmPath, i: int, played: Playback | None = None) -> Rollout:
        """Score system ``i`` of ``path``; with ``physics``, after playing its joints on the simulated arm
        (:meth:`World.playback_batch`), or as ``played`` there."""
        s = self.setup
        position, velocity, hand = path.position[:, i], path.velocity[:, i], path.hand_path[:, i]
        joints, collided, contact = path.joint_angles[:, i], bool(path.collided[i]), path.contact[i]
        if self.physics:
            if played is None:
                played = s.world.playback_batch([joints], s.model.dt)[0]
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
    info = {"joint_angles": joints, "collided": collided, "contact": contact, "distance": distance,
            "reason": _reason(collided, contact, arrived, distance, setup)}  # fmt: skip
    return Rollout(r, not collided and arrived, hand, info)


def score_batch(
    path: ArmPath,
    first_velocity: np.ndarray,
    goal: np.ndarray,
    setup: ArmSetup,
    weights: tuple[float, float, float, float],
    tolerance: float,
) -> list[Rollout]:
    """:func:`score` of every system of a kinematic ``path`` (its DS states in the problem's space), the
    rewards (4.14-4.15) and the success tests computed as arrays; equal to N calls of :func:`score` to
    rounding."""
    r = reward_batch(
        path.t, path.position, path.velocity, first_velocity, goal, c=weights, tolerance=tolerance
    )
    ends = path.hand_path[-1]
    distances = np.linalg.norm(ends - setup.goal_point, axis=1)
    arrived = _reached_batch(ends, distances, setup)
    rollouts = []
    for i, (collided, contact) in enumerate(zip(path.collided.tolist(), path.contact, strict=True)):
        distance, ok = float(distances[i]), bool(arrived[i])
        info = {"joint_angles": path.joint_angles[:, i], "collided": collided, "contact": contact,
                "distance": distance, "reason": _reason(collided, contact, ok, distance, setup)}  # fmt: skip
        rollouts.append(Rollout(float(r[i]), not collided and ok, path.hand_path[:, i], info))
    return rollouts


def _reached_batch(ends: np.ndarray, distances: np.ndarray, setup: ArmSetup) -> np.ndarray:
    """:func:`~studio.arm.setup.reached` of N final hand positions (N, 3), their ``distances`` (N,) to the
    goal point given."""
    target = setup.target
    if target is not None and target.kind == "box":
        half = target.half_size
        rim = target.position[2] + half[2]
        inside = np.all(np.abs(ends[:, :2] - target.position[:2]) <= half[:2] - ENTRY_MARGIN, axis=1)
        return inside & (rim < ends[:, 2]) & (ends[:, 2] < rim + ENTRY_HEIGHT)
    return distances < GOAL_TOLERANCE


def _reason(collided: bool, contact: str | None, arrived: bool, distance: float, setup: ArmSetup) -> str:
    """Why a rollout failed, or "reached"."""
    if collided:
        return f"contact {contact}"
    if not arrived:
        return f"the hand ends {distance:.3f} m from the goal, not over the {setup.target.name}'s opening"
    return "reached"
