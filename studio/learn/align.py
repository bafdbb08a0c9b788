"""Dynamic Time Warping (DTW) of demonstrations onto a reference, before they are encoded in a GMM (3.4.2).

The accumulated cost D(i, j) = |a_i - b_j| + min(D(i-1, j), D(i, j-1), D(i-1, j-1)) is filled row by row
and the best path read back from (n, m), in a loop compiled by numba (BSD-2-Clause; imported on first use,
the machine code cached on disk).
"""

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.distance import cdist

from studio.exceptions import DemonstrationError, InvalidInput


@dataclass(frozen=True)
class Alignment:
    """Demonstrations aligned on a reference and resampled on a common time base.

    Attributes
    ----------
    t : ndarray of shape (n_samples,)
        Common time base, spanning the reference's time [s] (or its sample indices when no time was given).
    trajectories : ndarray of shape (N, n_samples, d)
    reference : int
        Index of the reference demonstration.
    distances : ndarray of shape (N,)
        DTW distance of each demonstration to the reference before alignment.
    """

    t: np.ndarray
    trajectories: np.ndarray
    reference: int
    distances: np.ndarray


def dtw_path(a: ArrayLike, b: ArrayLike) -> tuple[float, np.ndarray]:
    """DTW distance (sum of Euclidean costs along the best path) and the path.

    Parameters
    ----------
    a : array-like of shape (n,) or (n, d)
    b : array-like of shape (m,) or (m, d)

    Returns
    -------
    distance : float
    path : ndarray of shape (L, 2)
        Index pairs (i, j) from (0, 0) to (n - 1, m - 1), non-decreasing in both and moving by at most 1;
        where steps tie, the diagonal is taken first, then (i - 1, j).
    """
    a, b = _check_pair(a, b)
    D = _kernels()[0](a, b)
    path = np.empty((len(a) + len(b) - 1, 2), dtype=np.int64)
    length = _kernels()[1](D, path)
    return float(D[-1, -1]), path[len(path) - length :].copy()


def dtw_distance(a: ArrayLike, b: ArrayLike) -> float:
    """DTW distance of curves (n, d) and (m, d): the sum of Euclidean costs along the best path."""
    return float(_kernels()[2](*_check_pair(a, b)))


def align_demonstrations(
    demonstrations: Sequence[ArrayLike] | Sequence[tuple[ArrayLike, ArrayLike]],
    *,
    reference: int | None = None,
    n_samples: int | None = None,
) -> Alignment:
    """Align each demonstration on a reference by DTW and resample all on a common time base.

    Each reference sample receives the mean of the demonstration samples the DTW path matches to it.

    Parameters
    ----------
    demonstrations : list of array-like of shape (T_i, d), or of pairs ((T_i,), (T_i, d)) with time [s]
    reference : int or None, default=None
        Index of the reference; default the medoid (least summed distance to the others once all are
        resampled linearly to the mean length).
    n_samples : int or None, default=None
        Length of the common time base; default the reference's length.

    Returns
    -------
    Alignment
    """
    times, curves = _check_demonstrations(demonstrations)
    N = len(curves)
    if reference is None:
        length = round(np.mean([len(c) for c in curves]))
        flat = np.stack(
            [_resample(np.linspace(0, 1, len(c)), c, np.linspace(0, 1, length)).ravel() for c in curves]
        )
        reference = int(np.argmin(cdist(flat, flat).sum(axis=1)))
    if not 0 <= reference < N:
        raise InvalidInput(f"reference must be in 0..{N - 1}, got {reference}", field="reference")
    t_ref, x_ref = times[reference], curves[reference]
    n_samples = len(x_ref) if n_samples is None else n_samples
    if n_samples < 2:
        raise InvalidInput(f"n_samples must be >= 2, got {n_samples}", field="n_samples")
    t = np.linspace(t_ref[0], t_ref[-1], n_samples)
    aligned, distances = np.empty((N, n_samples, x_ref.shape[1])), np.empty(N)
    for n, x in enumerate(curves):
        distances[n], path = dtw_path(x_ref, x)
        counts = np.bincount(path[:, 0], minlength=len(x_ref))[:, None]
        warped = np.zeros_like(x_ref)
        np.add.at(warped, path[:, 0], x[path[:, 1]])
        aligned[n] = _resample(t_ref, warped / counts, t)
    return Alignment(t, aligned, reference, distances)


@lru_cache(maxsize=1)
def _kernels() -> tuple[Callable[..., np.ndarray], Callable[..., int], Callable[..., float]]:
    """The compiled loops: ``accumulated(a (n, d), b (m, d))`` -> D (n + 1, m + 1), with an infinite border
    and D(0, 0) = 0; ``backtrack(D, path (n + m - 1, 2))`` -> L, the path's length, written into the last
    L rows of ``path``; ``distance(a, b)`` -> D(n, m) in the same operations, two rows of D at a time."""
    import numba  # 0.3 s to import: only when the first DTW runs

    @numba.njit(cache=True)
    def accumulated(a, b):
        n, m, d = a.shape[0], b.shape[0], a.shape[1]
        D = np.full((n + 1, m + 1), np.inf)
        D[0, 0] = 0.0
        for i in range(1, n + 1):
            for j in range(1, m + 1):
                squared = 0.0
                for k in range(d):
                    squared += (a[i - 1, k] - b[j - 1, k]) ** 2
                D[i, j] = math.sqrt(squared) + min(min(D[i - 1, j], D[i, j - 1]), D[i - 1, j - 1])
        return D

    @numba.njit(cache=True)
    def backtrack(D, path):
        i, j, k = D.shape[0] - 1, D.shape[1] - 1, path.shape[0] - 1
        path[k, 0], path[k, 1] = i - 1, j - 1
        while i > 1 or j > 1:  # Ties go to the diagonal, then to (i - 1, j).
            diagonal, up, left = D[i - 1, j - 1], D[i - 1, j], D[i, j - 1]
            if diagonal <= up and diagonal <= left:
                i, j = i - 1, j - 1
            elif up <= left:
                i = i - 1
            else:
                j = j - 1
            k -= 1
            path[k, 0], path[k, 1] = i - 1, j - 1
        return path.shape[0] - k

    @numba.njit(cache=True)
    def distance(a, b):
        n, m, d = a.shape[0], b.shape[0], a.shape[1]
        previous, row = np.full(m + 1, np.inf), np.full(m + 1, np.inf)
        previous[0] = 0.0
        for i in range(1, n + 1):
            row[0] = np.inf
            for j in range(1, m + 1):
                squared = 0.0
                for k in range(d):
                    squared += (a[i - 1, k] - b[j - 1, k]) ** 2
                row[j] = math.sqrt(squared) + min(min(previous[j], row[j - 1]), previous[j - 1])
            previous, row = row, previous
        return previous[m]

    return accumulated, backtrack, distance


def _resample(t: np.ndarray, x: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t_new, t, x[:, k]) for k in range(x.shape[1])])


def _as_curve(x: ArrayLike, field: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    if x.ndim != 2 or len(x) < 2:
        raise InvalidInput(f"{field} must have shape (T >= 2, d), got {x.shape}", field=field)
    if not np.all(np.isfinite(x)):
        raise InvalidInput(f"{field} must be finite (no NaN or inf)", field=field)
    return x


def _check_pair(a: ArrayLike, b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    a, b = _as_curve(a, "a"), _as_curve(b, "b")
    if a.shape[1] != b.shape[1]:
        raise InvalidInput(
            f"a and b must have the same dimension, got {a.shape[1]} and {b.shape[1]}", field="b"
        )
    return a, b


def _check_demonstrations(
    demonstrations: Sequence[ArrayLike] | Sequence[tuple[ArrayLike, ArrayLike]],
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    if len(demonstrations) == 0:
        raise DemonstrationError("demonstrations must hold at least 1 demonstration", field="demonstrations")
    times, curves = [], []
    for n, item in enumerate(demonstrations):
        field = f"demonstrations[{n}]"
        if isinstance(item, tuple):
            t, x = np.asarray(item[0], dtype=float), _as_curve(item[1], field)
            if t.shape != (len(x),) or not np.all(np.diff(t) > 0):
                raise DemonstrationError(
                    f"{field}: time must have shape ({len(x)},), strictly increasing", field=field
                )
        else:
            x = _as_curve(item, field)
            t = np.arange(len(x), dtype=float)
        times.append(t)
        curves.append(x)
    if len({x.shape[1] for x in curves}) > 1:
        raise DemonstrationError("all demonstrations must have the same dimension d", field="demonstrations")
    return times, curves
