"""Accuracy metrics of a learned motion against LASA demonstrations (ds-opt's protocol; Lemme et al. 2015).

- velocity RMSE: sqrt(mean_n |f(x_n) - x._n|^2) over the demonstrated samples [mm/s];
- direction error: mean_n |1 - cos(f(x_n), x._n)| in [0, 2];
- DTW distance between a rollout and the demonstration: the sum of Euclidean distances along the best
  warping path [mm] (not normalised by the path length; ds-opt's ``dtw`` sums the same costs);
- swept error area (Lemme, Meirovitch, Khansari-Zadeh, Flash, Billard & Steil 2015, Paladyn 6): both curves
  resampled to the same number of points, the sum of the areas of the quadrilaterals
  (r_i, r_i+1, d_i+1, d_i) they enclose [mm^2].
"""

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput
from studio.learn.align import dtw_distance

__all__ = ["direction_error", "dtw_distance", "resample", "swept_error_area", "velocity_rmse"]


def velocity_rmse(predicted: ArrayLike, demonstrated: ArrayLike) -> float:
    """sqrt(mean_n |predicted_n - demonstrated_n|^2) of velocities of shape (N, d)."""
    p, v = _pair(predicted, demonstrated)
    return float(np.sqrt(np.mean(np.sum((p - v) ** 2, axis=1))))


def direction_error(predicted: ArrayLike, demonstrated: ArrayLike) -> float:
    """mean_n |1 - cos(predicted_n, demonstrated_n)| of velocities of shape (N, d), in [0, 2].

    Samples where the demonstrated velocity is 0 have no direction and are left out; a predicted velocity
    of 0 counts as orthogonal (error 1).
    """
    p, v = _pair(predicted, demonstrated)
    speed_p, speed_v = np.linalg.norm(p, axis=1), np.linalg.norm(v, axis=1)
    keep = speed_v > 0
    if not np.any(keep):
        raise InvalidInput("demonstrated must hold at least one non-zero velocity", field="demonstrated")
    denominator = speed_p[keep] * speed_v[keep]
    dot = np.sum(p[keep] * v[keep], axis=1)
    cos = np.divide(dot, denominator, out=np.zeros_like(dot), where=denominator > 0)
    return float(np.mean(np.abs(1.0 - cos)))


def resample(curve: ArrayLike, n_points: int) -> np.ndarray:
    """``curve`` (T, d) linearly interpolated at ``n_points`` evenly spaced sample positions (same span)."""
    x = _curve(curve, "curve")
    if n_points < 2:
        raise InvalidInput(f"n_points must be >= 2, got {n_points}", field="n_points")
    s, s_new = np.linspace(0.0, 1.0, len(x)), np.linspace(0.0, 1.0, n_points)
    return np.column_stack([np.interp(s_new, s, x[:, k]) for k in range(x.shape[1])])


def swept_error_area(rollout: ArrayLike, demonstrated: ArrayLike, n_points: int | None = None) -> float:
    """Swept error area (Lemme et al. 2015) between two planar curves (T_r, 2) and (T_d, 2) [units^2].

    Both are resampled to ``n_points`` (default: the longer length) evenly spaced samples; the area is the
    sum over i of the area of the quadrilateral (r_i, r_i+1, d_i+1, d_i) by the shoelace formula (exact for
    a simple quadrilateral, convex or not).
    """
    r, d = _curve(rollout, "rollout"), _curve(demonstrated, "demonstrated")
    if r.shape[1] != 2 or d.shape[1] != 2:
        raise InvalidInput(f"curves must be planar (T, 2), got {r.shape} and {d.shape}", field="rollout")
    n = max(len(r), len(d)) if n_points is None else n_points
    r, d = resample(r, n), resample(d, n)
    corners = np.stack([r[:-1], r[1:], d[1:], d[:-1]], axis=1)  # (n - 1, 4, 2), in order around the quad
    x, y = corners[..., 0], corners[..., 1]
    twice_area = np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    return float(0.5 * np.sum(np.abs(twice_area)))


def _curve(x: ArrayLike, field: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or len(x) < 2:
        raise InvalidInput(f"{field} must have shape (T >= 2, d), got {x.shape}", field=field)
    if not np.all(np.isfinite(x)):
        raise InvalidInput(f"{field} must be finite (no NaN or inf)", field=field)
    return x


def _pair(predicted: ArrayLike, demonstrated: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    p, v = np.asarray(predicted, dtype=float), np.asarray(demonstrated, dtype=float)
    if p.ndim != 2 or p.shape != v.shape or len(p) == 0:
        raise InvalidInput(
            f"predicted and demonstrated must both have shape (N >= 1, d), got {p.shape} and {v.shape}",
            field="predicted",
        )
    return p, v
