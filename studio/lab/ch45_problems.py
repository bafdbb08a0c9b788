"""Relearning problems of the chapter 4-5 experiments that the arm problem does not give directly.

:class:`FirstVersionProblem` is the first version of the system (4.6.1): gamma v1 (4.4), the motion stops at
T, and the reward (4.13) scores the modulation trajectory xi^m alone. :class:`ForbiddenVolumeProblem` is the
chess task (A.1): the hand-space DS scored by (A.1)-(A.2), success when the hand never entered V and ends on
the grasp point. Both wrap :class:`studio.arm.reaching.ArmReachingProblem` and keep its parameters and bounds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from studio.arm.path import roll
from studio.arm.reaching import ArmReachingProblem, score
from studio.learn.dynamics import Context, ModulatedDS
from studio.learn.improve.base import Rollout
from studio.learn.improve.policy import GMRPolicy, ProfileRollouts
from studio.learn.rewards import reward_first_version, reward_forbidden_volume
from studio.sim.scene import Scene
from studio.tasks import chess


@dataclass(frozen=True, eq=False)
class FirstVersionProblem(ProfileRollouts):
    """The first version of 4.6.1 on the arm: only the modulation xi^m is optimised.

    A rollout integrates the joint-space DS modulated by xi.^m with gamma v1 (4.4) for exactly T steps
    (T^g = T), with the arm's collision test; its success is the arm's (no contact, hand over the box). The
    reward is (4.13) on xi.^m itself, -c1 sum_t |xi.^m_t - xi.^m_t,q=1| - c2 |xi^m_T - xi^g|, where
    xi^m_T = xi_0 + sum_t xi.^m_t dt is where the modulation alone would end.
    """

    inner: ArmReachingProblem
    c1: float = 1.0
    c2: float = 100.0

    @property
    def policy(self) -> GMRPolicy:
        """The inner problem's speed policy (exploration 4.12 around it)."""
        return self.inner.policy

    def initial_parameters(self) -> np.ndarray:
        """The joint-speed GMM's output means (K * n,)."""
        return self.inner.initial_parameters()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """+-joint speed limits (4.7.1)."""
        return self.inner.bounds()

    def simulate(self, modulation: np.ndarray) -> list[Rollout]:
        """Roll out the gamma-v1 DS for each of N profiles (T, N, n), scored by (4.13)."""
        p, s = self.inner, self.inner.setup
        n = modulation.shape[1]
        ds = ModulatedDS(modulation, s.model.dt, gamma="v1", lower=s.arm.lower, upper=s.arm.upper)
        state = ds.initial_state(np.tile(p.start, (n, 1)))
        path = roll(
            ds,
            state,
            Context(p.goal.copy()),
            len(modulation),
            s.arm,
            s.collision,
            joints0=np.tile(s.start_joints, (n, 1)),
            cartesian=False,
        )
        out = []
        for i in range(n):
            scored = score(
                path.t,
                path.position[:, i],
                path.velocity[:, i],
                path.hand_path[:, i],
                path.joint_angles[:, i],
                bool(path.collided[i]),
                path.contact[i],
                p.policy.profile0,
                p.goal,
                s,
                p.weights,
                p.tolerance,
            )
            end = p.start + modulation[:, i].sum(axis=0) * s.model.dt
            r = reward_first_version(modulation[:, i], p.policy.profile0, end, p.goal, c1=self.c1, c2=self.c2)
            out.append(replace(scored, reward=r))
        return out


@dataclass(frozen=True, eq=False)
class ForbiddenVolumeProblem:
    """The chess task (A.1): the modulated DS scored by (A.1)-(A.2) against the volume V.

    ``inner`` is an :class:`ArmReachingProblem` on the chess scene with the piece as goal: in joint space
    (the chapter-4 system, as A.1 runs it) or in hand space (ours).
    Success (the stopping condition of A.1): no contact, the hand never inside V and ending within
    :data:`studio.arm.setup.GOAL_TOLERANCE` of the grasp point (:func:`studio.tasks.chess.success`).
    """

    inner: ArmReachingProblem
    scene: Scene
    c: tuple[float, float, float] = (0.1, 10.0, 100.0)

    def initial_parameters(self) -> np.ndarray:
        """The speed GMM's output means (K * d,)."""
        return self.inner.initial_parameters()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The inner problem's bounds: the joint speed limits, or the hand speed limit."""
        return self.inner.bounds()

    def rescore(self, rollout: Rollout) -> Rollout:
        """``rollout`` with the reward (A.1) and the chess success test: in the inner problem's space (the
        joint speeds and posture in joint space, A.1), the penalty P_t always on the hand in V (A.2)."""
        hand = rollout.trajectory
        inside = chess.inside_forbidden(self.scene)
        if self.inner.space == "joint":
            state = np.asarray(rollout.info["joint_angles"], dtype=float)

            def in_volume(_: np.ndarray) -> np.ndarray:
                return inside(hand)
        else:
            state, in_volume = hand, inside
        velocity = np.gradient(state, self.inner.setup.model.dt, axis=0)
        r = reward_forbidden_volume(
            state, velocity, self.inner.policy.profile0, self.inner.goal, in_volume, c=self.c
        )
        collided = bool(rollout.info["collided"])
        info = {**rollout.info, "steps_in_V": int(np.count_nonzero(inside(hand)))}
        return Rollout(r, chess.success(hand, self.scene, collided), hand, info)

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        """Noise-free rollout for ``params`` (P,), scored by (A.1)."""
        return self.rescore(self.inner.rollout(params, rng))

    def rollout_batch(self, params: np.ndarray, rng: np.random.Generator) -> list[Rollout]:
        """Rollouts of the rows of ``params`` (N, P), scored by (A.1)."""
        return [self.rescore(r) for r in self.inner.rollout_batch(params, rng)]

    def explore(self, params: np.ndarray, rng: np.random.Generator) -> tuple[Rollout, np.ndarray]:
        """A noisy rollout (4.12) scored by (A.1), and its psi."""
        rollout, psi = self.inner.explore(params, rng)
        return self.rescore(rollout), psi

    def explore_batch(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray]]:
        """``count`` noisy rollouts (4.12) stepped together, scored by (A.1), with their psi."""
        return [(self.rescore(r), psi) for r, psi in self.inner.explore_batch(params, count, rng)]

    def explore_ahead(
        self, params: np.ndarray, count: int, rng: np.random.Generator
    ) -> list[tuple[Rollout, np.ndarray, dict[str, Any]]]:
        """:meth:`explore_batch`, each episode with the rng's state right after its draws, so that eNAC rolls
        episodes ahead and rewinds the unused ones (:class:`~studio.learn.improve.nac.Ahead`)."""
        rolled = self.inner.explore_ahead(params, count, rng)
        return [(self.rescore(r), psi, state) for r, psi, state in rolled]
