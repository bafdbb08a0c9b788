"""What a :class:`~studio.learn.gmm.GMM` accepts: its parameters' ranges, and demonstrations stacked as
samples ``[t, xi]`` with the demonstration index of each."""

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import DemonstrationError, InvalidInput
from studio.learn.gaussian import precision_cholesky
from studio.learn.selection import SELECTIONS


def stack_demonstrations(
    t: ArrayLike | None, trajectories: Sequence[ArrayLike] | Sequence[tuple[ArrayLike, ArrayLike]]
) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``[t, xi]`` of every demonstration (N, 1 + d) and the demonstration of each (N,).

    ``t`` is the common time base (T,), or None when each item of ``trajectories`` is a pair
    ``(t_i, xi_i)``; :class:`DemonstrationError` names what does not fit.
    """
    if len(trajectories) == 0:
        raise DemonstrationError("trajectories must hold at least 1 demonstration", field="trajectories")
    pairs = [(t, x) for x in trajectories] if t is not None else list(trajectories)
    blocks = []
    for i, pair in enumerate(pairs):
        if len(pair) != 2:
            raise DemonstrationError(
                f"trajectories[{i}] must be a (t_i, x_i) pair when t is None", field="trajectories"
            )
        ti, xi = np.asarray(pair[0], dtype=float), np.asarray(pair[1], dtype=float)
        xi = xi[:, None] if xi.ndim == 1 else xi
        if ti.ndim != 1 or xi.ndim != 2 or len(ti) != len(xi):
            raise DemonstrationError(
                f"trajectories[{i}] must be (T, d) with T = len(t) = {len(ti)}, got shape {xi.shape}",
                field="trajectories",
            )
        blocks.append(np.column_stack([ti, xi]))
    if len({b.shape[1] for b in blocks}) > 1:
        raise DemonstrationError(
            "all demonstrations must have the same number of columns d", field="trajectories"
        )
    groups = np.concatenate([np.full(len(b), i) for i, b in enumerate(blocks)])
    return np.vstack(blocks), groups


def check_params(gmm: Any, n_features: int) -> None:
    """:class:`InvalidInput` naming the first parameter of ``gmm`` (a :class:`~studio.learn.gmm.GMM`) out of
    its range for data of ``n_features`` columns."""
    K = gmm.n_components
    if not (K == "auto" or (isinstance(K, int | np.integer) and K >= 1)):
        raise InvalidInput(f"n_components must be an int >= 1 or 'auto', got {K!r}", field="n_components")
    for name in ("max_components", "n_init", "max_iter"):
        if not (isinstance(getattr(gmm, name), int | np.integer) and getattr(gmm, name) >= 1):
            raise InvalidInput(f"{name} must be an int >= 1, got {getattr(gmm, name)!r}", field=name)
    if gmm.samples_per_demo < 2:
        raise InvalidInput(
            f"samples_per_demo must be >= 2, got {gmm.samples_per_demo}", field="samples_per_demo"
        )
    if gmm.selection not in SELECTIONS:
        raise InvalidInput(
            f"selection must be one of {SELECTIONS}, got {gmm.selection!r}", field="selection"
        )
    if not (gmm.reg_covar > 0 and gmm.tol > 0):
        raise InvalidInput("reg_covar and tol must be > 0", field="reg_covar")
    if gmm.time_column is not None and not 0 <= gmm.time_column < n_features:
        raise InvalidInput(
            f"time_column must be None or in 0..{n_features - 1}, got {gmm.time_column}",
            field="time_column",
        )


def check_mixture(
    priors: ArrayLike, means: ArrayLike, covariances: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Priors (K,), means (K, D) and covariances (K, D, D) as float arrays: finite, priors summing to 1,
    covariances symmetric positive definite (:class:`InvalidInput` or ``ModelError`` otherwise)."""
    priors = np.asarray(priors, dtype=float)
    means = np.atleast_2d(np.asarray(means, dtype=float))
    covariances = np.asarray(covariances, dtype=float)
    K, D = means.shape
    if priors.shape != (K,) or covariances.shape != (K, D, D):
        raise InvalidInput(
            f"priors (K,), means (K, D), covariances (K, D, D) must agree; got {priors.shape}, "
            f"{means.shape}, {covariances.shape}",
            field="covariances",
        )
    if not (
        np.all(np.isfinite(priors)) and np.all(np.isfinite(means)) and np.all(np.isfinite(covariances))
    ):
        raise InvalidInput("priors, means and covariances must be finite", field="means")
    if np.any(priors < 0) or not np.isclose(priors.sum(), 1.0):
        raise InvalidInput("priors must be >= 0 and sum to 1", field="priors")
    precision_cholesky(covariances)  # Raises when a covariance is not symmetric positive definite.
    return priors, means, covariances
