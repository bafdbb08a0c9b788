"""Expectation-maximisation of a full-covariance Gaussian mixture (scikit-learn), best of several starts.

The first start slices the data into K equal time intervals (when a time column is given), so that the
states come out ordered in time; the others are k-means++ seeds. scikit-learn is imported on the first fit,
so that importing the package (the server's start-up) does not pay for it.
"""

from __future__ import annotations

import sys
import warnings
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from studio.exceptions import ModelError

if TYPE_CHECKING:
    from sklearn.mixture import GaussianMixture
    from threadpoolctl import ThreadpoolController


def best_of_em(
    Z: np.ndarray,
    K: int,
    *,
    n_init: int,
    reg_covar: float,
    max_iter: int,
    tol: float,
    time_column: int | None,
    random_state: int,
    first_start: int = 0,
) -> GaussianMixture:
    """Best of EM runs ``first_start..n_init - 1`` on standardised data Z (run 0 the time-binned start, the
    others k-means++ seeded ``random_state + i``); ``first_start=1`` runs only the k-means++ starts.

    BLAS and OpenMP run on one thread (:func:`thread_pools`): the matrices are tiny (D <= ~10), and
    spreading them over threads makes EM tens of times slower on a loaded machine.

    Raises
    ------
    ModelError
        When scikit-learn's EM meets an ill-defined covariance.
    """
    from sklearn.exceptions import ConvergenceWarning  # imported here: `import studio.learn` stays light
    from sklearn.mixture import GaussianMixture

    with thread_pools().limit(limits=1):
        best, best_score = None, -np.inf
        for i in range(first_start, n_init):
            init = time_binned_init(Z, K, time_column, reg_covar) if i == 0 else {}
            gm = GaussianMixture(
                K,
                covariance_type="full",
                reg_covar=reg_covar,
                max_iter=max_iter,
                tol=tol,
                init_params="k-means++",
                random_state=random_state + i,
                **init,
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                try:
                    gm.fit(Z)
                except ValueError as error:  # Ill-defined covariance in scikit-learn's EM.
                    raise ModelError(
                        f"EM failed for K={K}: increase reg_covar or lower n_components"
                    ) from error
            score = gm.score(Z)
            if score > best_score:
                best, best_score = gm, score
    return best


def thread_pools() -> ThreadpoolController:
    """threadpoolctl's view of every loaded BLAS (NumPy's and SciPy's OpenBLAS) and OpenMP library.

    Searching the loaded libraries costs ~10 ms, which ``threadpool_limits`` paid on every call, so the
    search runs again only once modules were imported since (an extension may bring its own OpenMP, as the
    robot models do); limiting the libraries found costs ~0.1 ms.
    """
    return _thread_pools(len(sys.modules))


@lru_cache(maxsize=1)
def _thread_pools(n_modules: int) -> ThreadpoolController:
    """The libraries loaded once ``n_modules`` modules are; scikit-learn's mixture module (SciPy's LAPACK,
    scikit-learn's OpenMP) first."""
    import sklearn.mixture  # noqa: F401
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def time_binned_init(
    Z: np.ndarray, K: int, time_column: int | None, reg_covar: float
) -> dict[str, np.ndarray]:
    """Weights, means and precisions of K equal time slices (equal-count slices if one is empty)."""
    if time_column is None:
        return {}
    t = Z[:, time_column]
    labels = np.minimum(((t - t.min()) / max(np.ptp(t), 1e-300) * K).astype(int), K - 1)
    if len(np.unique(labels)) < K:
        labels = np.minimum(np.argsort(np.argsort(t, kind="stable")) * K // len(t), K - 1)
    D = Z.shape[1]
    weights, means, precisions = np.empty(K), np.empty((K, D)), np.empty((K, D, D))
    for k in range(K):
        Zk = Z[labels == k]
        weights[k] = len(Zk) / len(Z)
        means[k] = Zk.mean(axis=0)
        diff = Zk - means[k]
        precisions[k] = np.linalg.inv(diff.T @ diff / len(Zk) + reg_covar * np.eye(D))
    return {"weights_init": weights, "means_init": means, "precisions_init": precisions}
