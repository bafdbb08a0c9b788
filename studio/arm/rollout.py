"""Reproductions by the learned DSs on the simulated arm and the relearning problem's entry point (4.5-4.8,
5.2-5.3).

:func:`reproduce_ds` runs the methods "ds", "potential-field" and "learned-ds" without learning, scored like
the relearning problem :class:`~studio.arm.reaching.ArmReachingProblem`; :func:`relearning_problem` builds
that problem for :func:`studio.learn.improve.registry.run`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from studio.arm.ds_model import attractor_trajectory
from studio.arm.goal_frame import GoalFrameDS, GoalFrameField
from studio.arm.path import BatchOfOne, BeforeStep, roll
from studio.arm.reaching import TAU, ArmReachingProblem
from studio.arm.setup import GOAL_TOLERANCE, ArmSetup, arm_setup, obstacle_repulsors
from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState, Repulsor
from studio.learn.improve.base import Rollout
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS
from studio.sim.arm_collision import ArmCollision, borrowed_world
from studio.sim.scene import Scene
from studio.sim.world import World

METHODS: tuple[str, ...] = ("ds", "potential-field", "learned-ds")
ALPHAS = (0.4, 0.4, 0.2)
"""alpha_1..3 of the potential field (5.1): DS to the goal, moving attractor, repulsors."""
LEARNED_ATTRACT = 4.0
"""Spring to the goal [1/s^2] that *our* setting adds to the learned DS (5.6-5.10), so it ends at the goal;
the thesis's DS has none (0)."""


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
    tau: float = TAU,
    built: tuple[World, ArmCollision] | None = None,
) -> ArmReachingProblem:
    """The :class:`ArmReachingProblem` for :func:`studio.learn.improve.registry.run`.

    Raises :class:`InvalidInput` when the goal is out of reach (the closest IK posture stays more than
    :data:`GOAL_TOLERANCE` from the goal point), the start touches something, or obstacles enclose the goal.
    ``seed`` is unused (rollouts are deterministic; exploration draws from the ``rng`` that ``run`` passes).
    ``tau`` shapes gamma v2 (4.5-4.8): ours :data:`~studio.arm.reaching.TAU`, the thesis's 35. ``built``:
    the world and collision test to use, as :func:`~studio.arm.setup.arm_setup` takes it (a pair lent by
    :func:`~studio.sim.arm_collision.borrowed_world` for as long as the problem is used).
    """
    del seed  # Deterministic.
    setup = arm_setup(robot, arm, scene, demonstrations, start, goal, model, built=built)
    if setup.goal_error > GOAL_TOLERANCE:
        raise InvalidInput(
            f"goal: out of reach, the closest hand position stays {setup.goal_error:.3f} m from "
            f"{np.round(setup.goal_point, 3).tolist()}",
            field="goal",
        )
    return ArmReachingProblem(setup, space, physics, n_steps, check_every, tau=tau)
