"""Expectation-maximisation of a full-covariance Gaussian mixture, best of several starts.

The first start slices the data into K equal time intervals (when a time column is given), so that the
states come out ordered in time; the others are k-means++ seeds drawn as scikit-learn draws them. The
iterations are scikit-learn's ``GaussianMixture`` (full covariances) written with the K states stacked in
arrays: the same starts, E- and M-steps, lower bound and stopping rule, equal to it up to rounding (a test
holds them to 1e-9) and about ten times faster on the studio's small data, which matters when K is chosen
by BIC (30 fits a frame). Nothing here imports scikit-learn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from studio.exceptions import ModelError

_EPS = 10 * np.finfo(float).eps  # added to the state counts, as scikit-learn does


@dataclass
class Mixture:
    """A fitted mixture on standardised data, with scikit-learn's attribute names."""

    weights_: np.ndarray  # (K,)
    means_: np.ndarray  # (K, D)
    covariances_: np.ndarray  # (K, D, D)
    precisions_cholesky_: np.ndarray  # (K, D, D), upper triangular U with U U^T = Sigma^-1
    converged_: bool
    n_iter_: int

    def score_samples(self, Z: np.ndarray) -> np.ndarray:
        """log p(z) of each row, (3.18)."""
        return _log_norm(_weighted_log_prob(Z, self.weights_, self.means_, self.precisions_cholesky_))

    def score(self, Z: np.ndarray) -> float:
        """Mean log-likelihood per sample."""
        return float(self.score_samples(Z).mean())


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
) -> Mixture:
    """Best of `n_init` EM runs on standardised data Z (the time-binned start first, then k-means++).

    BLAS runs on one thread: the matrices are tiny (D <= ~10), and spreading them over threads makes EM
    tens of times slower on a loaded machine.

    Raises
    ------
    ModelError
        When a covariance is not positive definite (an ill-defined state).
    """
    Z = np.asarray(Z, float)
    if len(Z) < K:
        raise ModelError(f"EM failed for K={K}: only {len(Z)} samples")
    with _blas_controller().limit(limits=1, user_api="blas"):
        best, best_score = None, -np.inf
        for i in range(n_init):
            if i == 0 and time_column is not None:
                start = time_binned_init(Z, K, time_column, reg_covar)
            else:
                start = kmeans_plusplus_init(Z, K, reg_covar, random_state + i)
            fitted = _em(Z, *start, K=K, reg_covar=reg_covar, max_iter=max_iter, tol=tol)
            score = fitted.score(Z)
            if score > best_score:
                best, best_score = fitted, score
    return best


@cache
def _blas_controller() -> Any:
    """threadpoolctl's view of the loaded BLAS, found once (a search of the loaded libraries costs ~5 ms)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _em(
    Z: np.ndarray,
    weights: np.ndarray,
    means: np.ndarray,
    prec_chol: np.ndarray,
    *,
    K: int,
    reg_covar: float,
    max_iter: int,
    tol: float,
) -> Mixture:
    """EM from a start until the mean log-likelihood (before the M-step) changes by less than `tol`."""
    lower, converged, n_iter = -np.inf, False, 0
    covariances = np.empty((K, Z.shape[1], Z.shape[1]))
    while n_iter < max_iter:
        n_iter += 1
        previous = lower
        weighted = _weighted_log_prob(Z, weights, means, prec_chol)
        log_norm = _log_norm(weighted)
        resp = np.exp(weighted - log_norm)  # (K, n)
        nk, means, covariances = _gaussian_parameters(Z, resp, reg_covar)
        weights = nk / nk.sum()
        prec_chol = _precision_cholesky(covariances, K)
        lower = float(log_norm.mean())
        if abs(lower - previous) < tol:
            converged = True
            break
    return Mixture(weights, means, covariances, prec_chol, converged, n_iter)


def _weighted_log_prob(
    Z: np.ndarray, weights: np.ndarray, means: np.ndarray, prec_chol: np.ndarray
) -> np.ndarray:
    """log pi_k + log N(z; mu_k, Sigma_k) of each state k and row z, shape (K, n)."""
    D = Z.shape[1]
    y = np.matmul(Z, prec_chol) - np.matmul(means[:, None, :], prec_chol)  # (K, n, D)
    log_det = np.log(np.diagonal(prec_chol, axis1=1, axis2=2)).sum(axis=1)
    squared = np.einsum("knd,knd->kn", y, y)
    return -0.5 * (D * math.log(2 * math.pi) + squared) + (log_det + np.log(weights))[:, None]


def _log_norm(weighted: np.ndarray) -> np.ndarray:
    """log sum_k exp(weighted[k]) of each column."""
    top = weighted.max(axis=0)
    return top + np.log(np.exp(weighted - top).sum(axis=0))


def _gaussian_parameters(
    Z: np.ndarray, resp: np.ndarray, reg_covar: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State counts (K,), means (K, D) and covariances (K, D, D) of responsibilities resp (K, n)."""
    nk = resp.sum(axis=1) + _EPS
    means = resp @ Z / nk[:, None]
    diff = Z[None, :, :] - means[:, None, :]
    covariances = np.matmul((resp[:, :, None] * diff).transpose(0, 2, 1), diff) / nk[:, None, None]
    D = Z.shape[1]
    covariances[:, np.arange(D), np.arange(D)] += reg_covar
    return nk, means, covariances


def _precision_cholesky(covariances: np.ndarray, K: int) -> np.ndarray:
    """U_k = L_k^-T for Sigma_k = L_k L_k^T (upper triangular, U U^T = Sigma^-1)."""
    from scipy.linalg.lapack import dtrtri

    try:
        chol = np.linalg.cholesky(covariances)
    except np.linalg.LinAlgError as error:
        raise ModelError(f"EM failed for K={K}: increase reg_covar or lower n_components") from error
    out = np.empty_like(chol)
    for k in range(K):
        inverse, info = dtrtri(chol[k], lower=1)
        if info != 0:
            raise ModelError(f"EM failed for K={K}: increase reg_covar or lower n_components")
        out[k] = inverse.T
    return out


def kmeans_plusplus_init(
    Z: np.ndarray, K: int, reg_covar: float, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weights, means and precision factors of K single samples, the seeds of :func:`kmeans_plusplus`."""
    resp = np.zeros((K, len(Z)))
    resp[np.arange(K), kmeans_plusplus(Z, K, np.random.RandomState(seed))] = 1.0
    nk, means, covariances = _gaussian_parameters(Z, resp, reg_covar)
    return nk / len(Z), means, _precision_cholesky(covariances, K)


def kmeans_plusplus(Z: np.ndarray, K: int, rng: np.random.RandomState) -> np.ndarray:
    """Indices of K seeds by greedy k-means++ with 2 + ln K trials a seed: scikit-learn's
    ``kmeans_plusplus`` (unit sample weights) step for step, so that the same seed draws the same samples."""
    n = len(Z)
    norms = np.einsum("ij,ij->i", Z, Z)
    ones = np.ones(n)

    def squared_distances(A: np.ndarray) -> np.ndarray:
        d = -2 * (A @ Z.T)
        d += np.einsum("ij,ij->i", A, A)[:, None]
        d += norms[None, :]
        return np.maximum(d, 0.0, out=d)

    trials = 2 + int(np.log(K))
    indices = np.full(K, -1, dtype=int)
    indices[0] = rng.choice(n, p=ones / ones.sum())
    closest = squared_distances(Z[indices[0], None])
    potential = closest @ ones
    for c in range(1, K):
        draws = rng.uniform(size=trials) * potential
        candidates = np.searchsorted(np.cumsum(ones * closest), draws)
        np.clip(candidates, None, n - 1, out=candidates)
        distances = squared_distances(Z[candidates])
        np.minimum(closest, distances, out=distances)
        potentials = distances @ ones.reshape(-1, 1)
        best = np.argmin(potentials)
        potential, closest, indices[c] = potentials[best], distances[best], candidates[best]
    return indices


def time_binned_init(
    Z: np.ndarray, K: int, time_column: int, reg_covar: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weights, means and precision factors of K equal time slices (equal-count slices if one is empty)."""
    t = Z[:, time_column]
    labels = np.minimum(((t - t.min()) / max(np.ptp(t), 1e-300) * K).astype(int), K - 1)
    if len(np.unique(labels)) < K:
        labels = np.minimum(np.argsort(np.argsort(t, kind="stable")) * K // len(t), K - 1)
    D = Z.shape[1]
    weights, means, covariances = np.empty(K), np.empty((K, D)), np.empty((K, D, D))
    for k in range(K):
        Zk = Z[labels == k]
        weights[k] = len(Zk) / len(Z)
        means[k] = Zk.mean(axis=0)
        diff = Zk - means[k]
        covariances[k] = diff.T @ diff / len(Zk) + reg_covar * np.eye(D)
    return weights, means, _precision_cholesky(covariances, K)
