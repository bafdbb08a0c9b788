"""The imitation cost H of (3.25)-(3.29) and the covariance-weighted metric of (3.41)-(3.42).

Pure functions on arrays. A frame of reference (joint angles, hand path, hand relative to an object) is a
(T, d) trajectory; its GMR mean and variance come from the demonstrations.

Reading of (3.27). The text maps the mean inverse variance through the decreasing f of (3.28) while saying
that a low variance must give a weight near 1. The weight here is f applied to the "effective" standard
deviation (mean_t 1 / Sigma_t^i)^(-1/2) - the mean inverse variance of (3.27) turned back into a deviation -
normalised by the variable's own spread across all demonstrations (``scale``): a variable that never differs
across the demonstrations weighs 1, one whose demonstrations differ as much as the signal itself weighs 0.
This makes the weights unit-free, so a frame in radians and one in metres compare.
"""

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput

_TINY = 1e-12


def transform(v: ArrayLike, v_min: ArrayLike = 0.0, v_max: ArrayLike = 1.0) -> np.ndarray:
    """f of (3.28): 1 below v_min, 0 above v_max, linear in between (elementwise, broadcast)."""
    v, v_min, v_max = np.asarray(v, float), np.asarray(v_min, float), np.asarray(v_max, float)
    span = np.maximum(v_max - v_min, _TINY)
    return np.clip((v_max - v) / span, 0.0, 1.0)


def variable_weights(variance: ArrayLike, scale: ArrayLike) -> np.ndarray:
    """Weights w_i in [0, 1] of each variable from its GMR variance along the trajectory (3.27).

    Parameters
    ----------
    variance : array of shape (T, d)
        Sigma_t^i, the GMR variance of each variable at each time step.
    scale : array of shape (d,)
        Spread (standard deviation over all samples of all demonstrations) of each variable; v_max of (3.28).

    Returns
    -------
    ndarray of shape (d,)
    """
    variance = np.maximum(np.asarray(variance, float), _TINY)
    scale = np.asarray(scale, float)
    mean_precision = np.mean(1.0 / variance, axis=0)
    effective_std = 1.0 / np.sqrt(mean_precision)
    # A variable constant over every demonstration (no spread at all) is as consistent as can be.
    return np.where(scale > 1e-9, transform(effective_std, 0.0, np.maximum(scale, _TINY)), 1.0)


def relevance(variance: ArrayLike, scale: ArrayLike) -> np.ndarray:
    """Time-varying relevance (T,) of a frame: f(sqrt(Sigma_t^i) / scale_i) averaged over its variables."""
    std = np.sqrt(np.maximum(np.asarray(variance, float), 0.0))
    return transform(std / np.maximum(np.asarray(scale, float), _TINY)).mean(axis=-1)


def frame_cost(
    reproduction: ArrayLike, target: ArrayLike, weights: ArrayLike, error_max: ArrayLike
) -> np.ndarray:
    """Cost of one frame, (1/d) sum_i w_i H(xi_i, xi_i^r) of (3.25)-(3.26).

    Parameters
    ----------
    reproduction : array of shape (..., T, d)
        xi^r, the candidate trajectories (any leading batch shape).
    target : array of shape (T, d)
        xi, the GMR mean.
    weights : array of shape (d,)
        w_i of (3.27).
    error_max : array of shape (d,)
        v_max of (3.28) for the mean absolute error e; an error of error_max or more costs 1.

    Returns
    -------
    ndarray of shape (...)
        In [0, 1].
    """
    e = np.mean(np.abs(np.asarray(reproduction, float) - np.asarray(target, float)), axis=-2)  # (..., d)
    h = 1.0 - transform(e, 0.0, error_max)  # (3.25)
    return np.mean(np.asarray(weights, float) * h, axis=-1)  # (3.26)


def frame_alphas(alphas: Mapping[str, float], present: Mapping[str, bool]) -> dict[str, float]:
    """Validated frame weights alpha (3.29): each in [0, 1], sum 1; missing frames 0, the rest rescaled.

    Parameters
    ----------
    alphas : mapping frame name -> alpha
    present : mapping frame name -> whether the frame can be evaluated (e.g. the object was seen)

    Raises
    ------
    InvalidInput
        If an alpha is outside [0, 1], they do not sum to 1 (within 1e-6), or every weighted frame is missing.
    """
    values = np.array([float(a) for a in alphas.values()])
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any((values < 0) | (values > 1)):
        raise InvalidInput(f"alphas must each be in [0, 1], got {dict(alphas)}", field="alphas")
    if abs(values.sum() - 1.0) > 1e-6:
        raise InvalidInput(f"alphas must sum to 1, got {values.sum():.6g}", field="alphas")
    kept = {name: float(a) if present.get(name, False) else 0.0 for name, a in alphas.items()}
    total = sum(kept.values())
    if total <= 0:
        raise InvalidInput(
            f"every frame with a non-zero alpha is missing; present: {[k for k, v in present.items() if v]}",
            field="alphas",
        )
    return {name: a / total for name, a in kept.items()}


def total_cost(frame_costs: Mapping[str, ArrayLike], alphas: Mapping[str, float]) -> np.ndarray:
    """H_tot of (3.29): sum over frames of alpha_f H_f (alphas already validated by :func:`frame_alphas`)."""
    return sum(alphas[name] * np.asarray(cost, float) for name, cost in frame_costs.items() if name in alphas)


def precision(covariance: ArrayLike, reg: float = 1e-6) -> np.ndarray:
    """W = Sigma^-1 of (3.42), regularised: (Sigma + (reg * mean diagonal + 1e-12) I)^-1, over (..., d, d)."""
    covariance = np.asarray(covariance, float)
    d = covariance.shape[-1]
    level = np.trace(covariance, axis1=-2, axis2=-1)[..., None, None] / d
    regularised = covariance + (reg * np.abs(level) + _TINY) * np.eye(d)
    w = np.linalg.inv(regularised)
    return 0.5 * (w + np.swapaxes(w, -1, -2))


def weighted_metric(reproduction: ArrayLike, target: ArrayLike, weight: ArrayLike) -> np.ndarray:
    """(xi^r - xi)^T W (xi^r - xi) of (3.41) at every time step.

    Parameters
    ----------
    reproduction, target : arrays of shape (T, d)
    weight : array of shape (T, d, d)
        W of (3.42), e.g. :func:`precision` of the GMR covariance.

    Returns
    -------
    ndarray of shape (T,)
    """
    r = np.asarray(reproduction, float) - np.asarray(target, float)
    return np.einsum("ti,tij,tj->t", r, np.asarray(weight, float), r)
