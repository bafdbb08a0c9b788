"""The DSs of chapter 5 in the frame of the goal, so a goal that moves during the motion is followed at once
(5.2.2, 6.2): the potential field whose attractor rides on the goal, and the learned DS on x - x^g.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from studio.learn.dynamics import Context, DSState
from studio.learn.learned_ds import LearnedDS
from studio.learn.potential import PotentialFieldDS


@dataclass(frozen=True)
class GoalFrameField:
    """The potential field (5.1) whose attractor's goal frame sits on ``context.goal`` at every step, so a
    goal that moves moves the attractor trajectory too (5.2.2, 6.2).

    Attributes: ``field`` built for the goal ``goal0`` (3,) [m]; ``goal_gain`` (T, 3, 3) from
    :func:`attractor_trajectory`.
    """

    field: PotentialFieldDS
    goal0: np.ndarray
    goal_gain: np.ndarray

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self.field.dt

    def step(self, state: DSState, context: Context) -> DSState:
        """One step of the field with the attractor shifted by gain x (x^g - x^g_0)."""
        shift = np.asarray(context.goal, float) - self.goal0
        field = self.field
        if np.any(shift):
            attractor = field.attractor + np.einsum("tij,j->ti", self.goal_gain, shift)
            field = replace(field, attractor=attractor)
        return field.step(state, context)


@dataclass(frozen=True)
class GoalFrameDS:
    """The learned DS (5.6-5.10) in the frame of the goal: it sees x - x^g, read from the context each step,
    so a goal that moves is followed at once."""

    inner: LearnedDS

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self.inner.dt

    def initial_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> DSState:
        """State at t = 0, at rest unless ``velocity`` is given."""
        return self.inner.initial_state(position, velocity)

    def step(self, state: DSState, context: Context) -> DSState:
        """One step of the learned DS on x - x^g, shifted back to the world."""
        goal = np.asarray(context.goal, float)
        local = DSState(state.t, state.position - goal, state.velocity)
        moved = self.inner.step(local, Context(np.zeros_like(goal)))
        return DSState(moved.t, moved.position + goal, moved.velocity, gamma=0.0)
