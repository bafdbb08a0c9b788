"""Episodic Natural Actor-Critic on the GMM means (thesis 4.5; Peters & Schaal 2008, table 2).

Each episode explores around the current parameters, in action space through the problem's ``explore`` (4.12)
or in parameter space, and adds phi = [sum_t psi_t; 1] and the return to the statistics A, b (4.24-4.27). The
regression [w; v] = (A + lambda I)^-1 b (4.28) gives the natural gradient w; once w is steady over a window
(angle test), the parameters move by the plain gradient (4.29) or Rprop (4.30-4.31), A and b are forgotten by
beta (4.32-4.33), and the new noise-free parameters are evaluated, which feeds the stopping rules of 4.5.5.
"""

from __future__ import annotations

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.improve.base import (
    BatchExploringProblem,
    BatchProblem,
    ExploringProblem,
    RewindableExploringProblem,
)
from studio.learn.improve.recorder import Recorder
from studio.learn.improve.rprop import Rprop

UPDATES: tuple[str, ...] = ("rprop", "gradient")
EXPLORATIONS: tuple[str, ...] = ("action", "parameter")
AHEAD = 8
"""Episodes rolled in one batch ahead of the regressions that consume them one by one (:class:`Ahead`)."""


def enac_regression(phi_outer: np.ndarray, phi_reward: np.ndarray, ridge: float) -> tuple[np.ndarray, float]:
    """Solve (4.28) with a ridge, [w; v] = (A + ridge I)^-1 b: the natural gradient w and the baseline v."""
    solution = np.linalg.solve(phi_outer + ridge * np.eye(len(phi_outer)), phi_reward)
    return solution[:-1], float(solution[-1])


def enac_gradient(psis: np.ndarray, rewards: np.ndarray, ridge: float = 1e-8) -> tuple[np.ndarray, float]:
    """Natural gradient from a batch of episodes: psi (n, P) = sum_t grad log pi, rewards (n,) (4.24-4.28)."""
    phi = np.column_stack([psis, np.ones(len(psis))])
    return enac_regression(phi.T @ phi, phi.T @ rewards, ridge)


def angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle [rad] between two vectors (pi when either is 0)."""
    norms = np.linalg.norm(a) * np.linalg.norm(b)
    if norms == 0.0:
        return float(np.pi)
    return float(np.arccos(np.clip(a @ b / norms, -1.0, 1.0)))


def reward_slope(rewards: np.ndarray) -> float:
    """Slope dL_r/dq of the least-squares line through ``rewards`` against the trial number (4.34)."""
    return float(np.polyfit(np.arange(len(rewards)), rewards, 1)[0])


def _regression(phi_outer: np.ndarray, phi_reward: np.ndarray, ridge: float, blocks: int) -> np.ndarray:
    """w of (4.28) from the whole statistics (``blocks`` 1), or one regression per mu_k (4.5.3: "applied
    separately on each mu_k"), each on its own o columns of psi and the constant, when ``blocks`` is K."""
    if blocks == 1:
        return enac_regression(phi_outer, phi_reward, ridge)[0]
    size = len(phi_reward) - 1
    chosen = np.column_stack([np.arange(size).reshape(blocks, -1), np.full(blocks, size)])  # (K, P / K + 1)
    outer = phi_outer[chosen[:, :, None], chosen[:, None, :]] + ridge * np.eye(chosen.shape[1])
    # The K systems in one stacked solve: LAPACK's solver on each, as K separate solves give it.
    return np.linalg.solve(outer, phi_reward[chosen][..., None])[:, :-1, 0].ravel()


def _episodes(
    recorder: Recorder, theta: np.ndarray, count: int, exploration: str, sigma: np.ndarray, batched: bool
) -> list[np.ndarray]:
    """Roll out ``count`` exploring episodes around ``theta``, as one batch where the problem offers one
    (``batched``: it is a :class:`BatchExploringProblem` for action exploration, a :class:`BatchProblem`
    for parameter exploration), record them as exploratory trials and return their psi: in action space
    (4.12) through ``explore`` or ``explore_batch``, or in parameter space, theta~ = theta + N(0, sigma^2),
    psi = (theta~ - theta) / sigma^2."""
    problem, rng = recorder.problem, recorder.rng
    if exploration == "action":
        if batched:
            samples = problem.explore_batch(theta, count, rng)
        else:
            samples = [problem.explore(theta, rng) for _ in range(count)]
    else:
        perturbed = theta + sigma * rng.standard_normal((count, len(theta)))
        if batched:
            rollouts = problem.rollout_batch(perturbed, rng)
        else:
            rollouts = [problem.rollout(row, rng) for row in perturbed]
        samples = list(zip(rollouts, (perturbed - theta) / sigma**2, strict=True))
    return [recorder.explore(theta, lambda sample=sample: sample) for sample in samples]


class Ahead:
    """Action-exploring episodes (4.12) rolled ahead around one theta in batches of at least ``ahead``, handed
    out in order; when theta moves, the draws of those not handed out are rewound, so the rng gives the
    same draws as episodes rolled one at a time (the problem is a :class:`RewindableExploringProblem`)."""

    def __init__(self, recorder: Recorder, ahead: int) -> None:
        self.recorder, self.ahead = recorder, ahead
        self.rolled: list[tuple] = []
        self.resume: dict | None = None

    def take(self, theta: np.ndarray, count: int, certain: int, limit: int) -> list[np.ndarray]:
        """Record the next ``count`` episodes around ``theta`` as exploratory trials and return their psi.
        ``certain`` (>= ``count``): episodes theta will surely be given before it can move, ``limit``: the
        most it can be given; a batch rolls ``certain`` episodes, or ``ahead`` more than are left."""
        if len(self.rolled) < count:
            more = min(limit, max(certain, len(self.rolled) + self.ahead)) - len(self.rolled)
            self.rolled += self.recorder.problem.explore_ahead(theta, more, self.recorder.rng)
        taken, self.rolled = self.rolled[:count], self.rolled[count:]
        psis = []
        for rollout, psi, state in taken:
            psis.append(self.recorder.explore(theta, lambda sample=(rollout, psi): sample))
            self.resume = state
        return psis

    def rewind(self) -> None:
        """Forget the episodes not handed out, and the rng draws they made."""
        if self.rolled:
            self.recorder.rng.bit_generator.state = self.resume
            self.rolled = []


def run_nac(
    recorder: Recorder,
    *,
    update: str = "rprop",
    exploration: str | None = None,
    sigma: float | np.ndarray | None = None,
    learning_rate: float = 0.1,
    ridge: float = 1e-8,
    window: int = 5,
    angle_tolerance: float = 5.0,
    max_episodes: int | None = None,
    forgetting: float = 0.0,
    delta0: float | np.ndarray | None = None,
    delta_max: float | np.ndarray | None = None,
    convergence_window: int | None = None,
    slope_tolerance: float = 1e-3,
    per_component: int | None = None,
    batch: int = 1,
    ahead: int = AHEAD,
) -> str:
    """eNAC with Rprop or plain-gradient updates, until a stopping rule ends the run.

    Parameters
    ----------
    update : {"rprop", "gradient"}, default="rprop"
        (4.30-4.31) or (4.29) with ``learning_rate`` alpha_learn.
    exploration : {"action", "parameter"}, optional
        "action": the noisy profile of (4.12) through the problem's ``explore`` (the thesis's; default when
        the problem has one); "parameter": theta + N(0, sigma^2) (ours on the arm).
    sigma : float or ndarray of shape (P,), optional
        Parameter-space exploration std, in the parameters' units; default 5 % of the bounds' range.
    ridge : float, default=1e-8
        lambda of the regression.
    window, angle_tolerance : int, float [deg], default=5, 5
        w has converged when its angle to each of the last ``window`` estimates is below ``angle_tolerance``.
    max_episodes : int, optional
        Update anyway after this many episodes since the last update (None: only the angle test).
    forgetting : float in [0, 1], default=0
        beta of (4.32-4.33); 0 resets the statistics after each update.
    delta0, delta_max : float or ndarray of shape (P,), optional
        Rprop steps in the parameters' units; defaults 2 % and 10 % of the bounds' range.
    convergence_window, slope_tolerance : int, float, optional
        Stop ("converged") when the slope of the line through the last ``convergence_window`` noise-free
        rewards is below ``slope_tolerance`` in absolute value (4.34). None: off.
    per_component : int, optional
        K: one regression per mu_k (4.5.3) on its P / K columns of psi, which needs P / K + 1 episodes
        instead of P + 1. None: one regression on all P parameters.
    batch : int, default=1
        Episodes rolled together between regressions; the first batch after an update holds at least the
        episodes the regression needs (P + 1, or P / K + 1), so most of an update's episodes are one batch.
    ahead : int, default=AHEAD
        With action exploration on a :class:`RewindableExploringProblem`: episodes rolled in one batch ahead
        of the regressions that take them one by one (:class:`Ahead`); the same draws and trials as rolled
        one at a time, to the rounding of the batch's reward sums (:func:`studio.learn.rewards.reward_batch`).

    Returns
    -------
    str
        "converged"; the other endings (success, reward threshold, budget, cancel) come from the recorder.
    """
    problem = recorder.problem
    lower, upper = recorder.lower, recorder.upper
    span = upper - lower
    if update not in UPDATES:
        raise InvalidInput(f"update must be one of {UPDATES}, got {update!r}", field="update")
    if exploration is None:
        exploration = "action" if isinstance(problem, ExploringProblem) else "parameter"
    if exploration not in EXPLORATIONS:
        raise InvalidInput(
            f"exploration must be one of {EXPLORATIONS}, got {exploration!r}", field="exploration"
        )
    if exploration == "action" and not isinstance(problem, ExploringProblem):
        raise InvalidInput("exploration 'action' needs a problem with explore()", field="exploration")
    if not 0.0 <= forgetting <= 1.0:
        raise InvalidInput(f"forgetting must be in [0, 1], got {forgetting!r}", field="forgetting")
    if window < 1:
        raise InvalidInput(f"window must be >= 1, got {window!r}", field="window")
    if batch < 1:
        raise InvalidInput(f"batch must be >= 1 (episodes), got {batch!r}", field="batch")
    if ahead < 1:
        raise InvalidInput(f"ahead must be >= 1 (episodes), got {ahead!r}", field="ahead")
    size = len(span)
    blocks = 1 if per_component is None else int(per_component)
    if blocks < 1 or size % blocks:
        raise InvalidInput(
            f"per_component must divide the {size} parameters (K), got {per_component!r}",
            field="per_component",
        )
    sigma = 0.05 * span if sigma is None else np.broadcast_to(np.asarray(sigma, dtype=float), span.shape)
    theta = np.clip(np.asarray(problem.initial_parameters(), dtype=float), lower, upper)
    rprop = Rprop(
        size,
        delta0=0.02 * span if delta0 is None else delta0,
        delta_min=1e-6 * span,
        delta_max=0.1 * span if delta_max is None else delta_max,
    )
    batched = isinstance(problem, BatchExploringProblem if exploration == "action" else BatchProblem)
    pool = None
    if exploration == "action" and isinstance(problem, RewindableExploringProblem):
        pool = Ahead(recorder, ahead)
    tolerance = np.deg2rad(angle_tolerance)
    phi_outer = np.zeros((size + 1, size + 1))
    phi_reward = np.zeros(size + 1)
    phi = np.ones(size + 1)  # [psi; 1] of one episode (4.26-4.27)
    needed = size // blocks + 1  # episodes before the first regression
    episodes = since_update = 0
    gradients: list[np.ndarray] = []
    evaluated = [recorder.history[-1].reward]

    while True:
        count = max(batch, needed - episodes)
        if max_episodes is not None:
            count = max(1, min(count, max_episodes - since_update))
        count = min(count, recorder.remaining)
        first = len(recorder.history)
        if pool is None:
            psis = _episodes(recorder, theta, count, exploration, sigma, batched)
        else:
            limit = recorder.remaining
            if max_episodes is not None:
                limit = min(limit, max_episodes - since_update)
            certain = count  # and, once regressions start, a batch per estimate the angle test awaits
            if episodes + count >= needed:
                certain += batch * max(0, window - len(gradients))
            psis = pool.take(theta, count, min(certain, limit), limit)
        for k, psi in enumerate(psis):
            phi[:-1] = psi
            phi_outer += np.outer(phi, phi)  # (4.26)
            phi_reward += phi * recorder.history[first + k].reward  # (4.27)
        episodes += count
        since_update += count
        if episodes < needed:
            continue
        w = _regression(phi_outer, phi_reward, ridge, blocks)  # (4.28)
        gradients.append(w)
        steady = len(gradients) > window and all(
            angle(w, g) <= tolerance for g in gradients[-window - 1 : -1]
        )
        if not steady and (max_episodes is None or since_update < max_episodes):
            continue
        since_update = 0
        if pool is not None:
            pool.rewind()
        step = rprop.step(w) if update == "rprop" else learning_rate * w  # (4.30-4.31) or (4.29)
        theta = np.clip(theta + step, lower, upper)
        phi_outer *= forgetting  # (4.32)
        phi_reward *= forgetting  # (4.33)
        episodes = 0 if forgetting == 0.0 else episodes
        gradients.clear()
        evaluated.append(recorder.evaluate(theta).reward)
        if convergence_window and len(evaluated) >= convergence_window:
            if abs(reward_slope(np.array(evaluated[-convergence_window:]))) < slope_tolerance:
                return "converged"
