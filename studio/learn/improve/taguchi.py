"""The extended Taguchi method (thesis 4.7.1; Weng, Yang & Elsherbeni 2007).

Each iteration runs the rows of an orthogonal array on three levels per parameter, scores them by the S/N
ratio eta = -20 log10 f of the fitness f = |r| (4.40-4.42), picks per parameter the level with the best mean
S/N in the response table (4.43), confirms that combination with one more rollout f_ref, re-centres on it,
shrinks the level difference by alpha_red and clips the levels to the bounds (4.44-4.47). It stops when
|f_ref(q) - f_ref(q-1)| < F (4.48, algorithms.md erratum) and the level difference has shrunk to
R_q / R_1 < ``range_tolerance``, the thesis's "complete convergence" (with F alone it stops whenever the
centre wins twice). One iteration costs N + 1 rollouts and is never cut by a stopping rule.
"""

from __future__ import annotations

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.improve.orthogonal import orthogonal_array, smallest_array, three_level_columns
from studio.learn.improve.recorder import Recorder
from studio.learn.rewards import fitness

_SMALLEST_FITNESS = 1e-12
CENTRES: tuple[str, ...] = ("mid-range", "initial")


def signal_to_noise(fitness_values: np.ndarray) -> np.ndarray:
    """S/N ratio eta = -20 log10 f (4.42); f is floored at 1e-12 to stay finite."""
    return -20.0 * np.log10(np.maximum(fitness_values, _SMALLEST_FITNESS))


def response_table(levels: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Mean S/N per level and parameter (4.43): ``levels`` (N, P) coded 0..2, ``eta`` (N,) -> (3, P)."""
    table = np.empty((3, levels.shape[1]))
    for m in range(3):
        chosen = levels == m
        table[m] = (chosen * eta[:, None]).sum(axis=0) / chosen.sum(axis=0)  # each level N/3 times
    return table


def speed_limit_bounds(velocity_limit: np.ndarray, n_components: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the GMM output means of a joint-speed model: +-velocity_limit [rad/s] per joint, for each of
    the K components, flattened component-major (K * n,) (thesis 4.7.1: the robot's speed specifications)."""
    upper = np.tile(np.asarray(velocity_limit, dtype=float), n_components)
    return -upper, upper


def acceleration_bounds(dim: int, n_components: int, limit: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Bounds +-limit [m/s^2] of the learned DS's output centres (K * d,) (thesis 5.5.1: 1 m/s^2)."""
    upper = np.full(n_components * dim, float(limit))
    return -upper, upper


def run_taguchi(
    recorder: Recorder,
    *,
    array: str | None = None,
    centre: str = "mid-range",
    reduction: float = 0.8,
    tolerance: float = 0.05,
    range_tolerance: float = 1e-3,
    max_iterations: int | None = None,
) -> str:
    """Extended Taguchi iterations until |f_ref(q) - f_ref(q-1)| < F and R_q / R_1 < ``range_tolerance``.

    Parameters
    ----------
    array : {"L9", "L18", "L27", "L54", "L81"}, optional
        Orthogonal array; default the smallest with a 3-level column per parameter.
    centre : {"mid-range", "initial"}, default="mid-range"
        Level 2 of the first iteration: the middle of the bounds (4.36), or the problem's initial parameters
        (the demonstrated model), clipped to the bounds.
    reduction : float in (0, 1), default=0.8
        alpha_red of (4.45).
    tolerance : float, default=0.05
        F of (4.48).
    range_tolerance : float in [0, 1), default=1e-3
        Convergence also needs R_q / R_1 = alpha_red^(q-1) below it (0.8^31 < 1e-3: about the thesis's 31
        iterations of 1716 trials); 1 (any range) is (4.48) alone.
    max_iterations : int, optional
        Stop ("converged") after this many iterations.

    Returns
    -------
    str
        "converged"; other endings come from the recorder.
    """
    lower, upper = recorder.lower, recorder.upper
    size = len(lower)
    if not 0.0 < reduction < 1.0:
        raise InvalidInput(f"reduction must be in (0, 1), got {reduction!r}", field="reduction")
    if not 0.0 <= range_tolerance <= 1.0:
        raise InvalidInput(
            f"range_tolerance must be in [0, 1], got {range_tolerance!r}", field="range_tolerance"
        )
    oa = orthogonal_array(smallest_array(size) if array is None else array)
    columns = three_level_columns(oa)
    if len(columns) < size:
        raise InvalidInput(
            f"array {array!r} has {len(columns)} 3-level columns, {size} parameters need more", field="array"
        )
    coded = np.asarray(oa[:, columns[:size]])  # (N, P)
    if centre not in CENTRES:
        raise InvalidInput(f"centre must be one of {CENTRES}, got {centre!r}", field="centre")
    if centre == "mid-range":
        level2 = 0.5 * (lower + upper)  # (4.36)
    else:
        level2 = np.clip(np.asarray(recorder.problem.initial_parameters(), dtype=float), lower, upper)
    spread = 0.25 * (upper - lower)  # (4.37)
    previous_reference: float | None = None
    iteration, shrunk = 0, 1.0  # shrunk: R_q / R_1
    while max_iterations is None or iteration < max_iterations:
        with recorder.iteration():
            levels = np.stack(
                [np.maximum(level2 - spread, lower), level2, np.minimum(level2 + spread, upper)]
            )
            experiments = levels[coded, np.arange(size)]  # (N, P), (4.38-4.39), (4.46-4.47)
            rollouts = recorder.evaluate_batch(experiments)
            eta = signal_to_noise(np.array([fitness(r.reward) for r in rollouts]))
            best = np.argmax(response_table(coded, eta), axis=0)
            level2 = levels[best, np.arange(size)]  # (4.44)
            reference = fitness(recorder.evaluate(level2).reward)  # f_ref(q)
            steady = previous_reference is not None and abs(reference - previous_reference) < tolerance
            if steady and shrunk < range_tolerance:  # (4.48) and the range has shrunk
                return recorder.converged()
        previous_reference = reference
        spread = reduction * spread  # (4.45)
        shrunk *= reduction
        iteration += 1
    return recorder.converged()
