"""A dynamical system learned from demonstrations: acceleration by GMR given position and speed (thesis 5.4).

A GMM on samples [xi, xi., xi..] gives, by conditioning on the joint input [xi; xi.] (5.8, algorithms.md
erratum), the acceleration at the current state; the trajectory is built step by step (5.5).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, DSState
from studio.learn.gmm import GMM
from studio.learn.gmr import ConditionalGMM, condition


@dataclass(frozen=True)
class LearnedDS:
    r"""The learned DS :math:`\ddot\xi = \sum_k h_k (\mu_{k,\ddot\xi} + \Sigma_{k,\ddot\xi s}
    \Sigma_{k,ss}^{-1}(s - \mu_{k,s}))` with :math:`s = [\xi; \dot\xi]` (5.6-5.9).

    Parameters
    ----------
    gmm : GMM
        Fitted on rows [xi (d), xi. (d), xi.. (d)] in that column order (D = 3 d).
    dt : float, default=0.01
        Time step [s] of the step-by-step integration.
    attract : float, default=0
        Gain [1/s^2] of an optional spring to ``context.goal`` added to the learned acceleration, so a goal
        that moves is followed; 0 keeps the learned dynamics alone (the thesis's 5.5).
    """

    gmm: GMM
    dt: float = 0.01
    attract: float = 0.0
    _conditional: ConditionalGMM = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        total = self.gmm.means_.shape[1]
        if total % 3:
            raise InvalidInput(f"the GMM must have 3 d columns [xi, xi., xi..], got {total}", field="gmm")
        if not self.dt > 0:
            raise InvalidInput(f"dt must be > 0 [s], got {self.dt!r}", field="dt")
        d = total // 3
        object.__setattr__(self, "_conditional", condition(self.gmm, range(2 * d), range(2 * d, 3 * d)))

    @property
    def dim(self) -> int:
        """d, the dimension of xi."""
        return self.gmm.means_.shape[1] // 3

    @property
    def output_means(self) -> np.ndarray:
        """The output centres mu_k,xi.. of shape (K, d): the parameters Taguchi learns (5.5.1)."""
        return self.gmm.means_[:, 2 * self.dim :].copy()

    def with_output_means(self, means: np.ndarray) -> LearnedDS:
        """A copy whose GMM has the output centres ``means`` (K, d); the GMM given is not changed."""
        new_means = self.gmm.means_.copy()
        new_means[:, 2 * self.dim :] = np.reshape(means, (len(new_means), self.dim))
        gmm = GMM.from_parameters(self.gmm.priors_, new_means, self.gmm.covariances_)
        return LearnedDS(gmm, self.dt, self.attract)

    def initial_state(self, position: np.ndarray, velocity: np.ndarray | None = None) -> DSState:
        """State at t = 0, at rest unless ``velocity`` is given."""
        position = np.asarray(position, dtype=float)
        velocity = np.zeros_like(position) if velocity is None else np.asarray(velocity, dtype=float)
        return DSState(0.0, position, velocity, gamma=0.0)

    def acceleration(self, state: DSState, context: Context) -> np.ndarray:
        """xi.. at ``state`` (5.8), plus the optional spring to the goal; N states (N, d) at once."""
        query = np.concatenate([state.position, state.velocity], axis=-1).reshape(-1, 2 * self.dim)
        acceleration = self._conditional.predict(query).mean.reshape(np.shape(state.position))
        if self.attract:
            acceleration = acceleration + self.attract * (context.goal - state.position)
        return acceleration

    def step(self, state: DSState, context: Context) -> DSState:
        """One semi-implicit Euler step: the acceleration at time t from the state at t - 1 (5.5)."""
        velocity = state.velocity + self.dt * self.acceleration(state, context)
        position = state.position + self.dt * velocity
        return DSState(state.t + self.dt, position, velocity, gamma=0.0)
