"""Choice of the number of GMM states K: BIC or held-out likelihood on subsampled demonstrations.

Densely sampled trajectories are autocorrelated and make BIC over-pick K (K = 10, the cap, on 8 box
demonstrations): successive samples of a demonstration are not independent draws. BIC therefore counts
n_eff = n / tau samples, tau the integrated autocorrelation time of the steps between successive samples
(:func:`autocorrelation_time`), which does not depend on how densely the demonstrations are sampled. Scores
are computed on standardised data and reported in the data's units through ``log_scale`` (the sum of the log
standard deviations). scikit-learn is imported by the EM when first used, not with this module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sklearn.mixture import GaussianMixture

SELECTIONS = ("bic", "heldout")
HELDOUT_FOLDS = 5
REFINE_MARGIN = 2.0  # In states: the other EM starts run where BIC is within 2 states' penalty of the lowest.

FitEM = Callable[[np.ndarray, int], "GaussianMixture"]


def subsample_demonstrations(groups: np.ndarray, samples_per_demo: int) -> np.ndarray:
    """Indices of up to `samples_per_demo` evenly spaced samples of each demonstration (group label)."""
    return np.concatenate(
        [
            idx[np.unique(np.linspace(0, len(idx) - 1, min(len(idx), samples_per_demo)).round().astype(int))]
            for idx in (np.flatnonzero(groups == g) for g in np.unique(groups))
        ]
    )


def autocorrelation_time(Z: np.ndarray, groups: np.ndarray, time_column: int | None = 0) -> float:
    """Integrated autocorrelation time tau = 1 + 2 sum_k rho_k of the steps between successive samples.

    The steps (the differences of successive rows of each demonstration, the time column left out) are
    centred per demonstration; rho_k is their autocorrelation at lag k pooled over demonstrations and
    dimensions, summed up to its first non-positive value. tau is in [1, shortest demonstration].
    """
    keep = [c for c in range(Z.shape[1]) if c != time_column]
    steps = []
    for g in np.unique(groups):
        block = np.diff(Z[groups == g][:, keep], axis=0)
        if len(block) > 1:
            steps.append(block - block.mean(axis=0))
    if not steps:
        return 1.0
    variance = sum(float((b * b).sum()) for b in steps)
    if variance <= 0.0:
        return 1.0
    longest = min(len(b) for b in steps)
    tau = 1.0
    for lag in range(1, longest):
        rho = sum(float((b[lag:] * b[:-lag]).sum()) for b in steps) / variance
        if rho <= 0.0:
            break
        tau += 2.0 * rho
    return float(np.clip(tau, 1.0, longest + 1))


def n_parameters(K: int, D: int) -> int:
    """Free parameters of a K-state full-covariance mixture in D dimensions: priors, means, covariances."""
    return K - 1 + K * D + K * D * (D + 1) // 2


def bic_scores(
    em: FitEM,
    Z: np.ndarray,
    max_components: int,
    log_scale: float,
    groups: np.ndarray | None = None,
    time_column: int | None = 0,
    refine: FitEM | None = None,
) -> dict[int, float]:
    """BIC = -2 (n_eff / n) log L + p ln n_eff for each K in 1..min(max_components, distinct samples).

    With ``groups`` (the demonstration of each row, rows in time order within each), n_eff = n / tau
    (:func:`autocorrelation_time`): each sample's log-likelihood counts 1 / tau. Without, n_eff = n (the
    plain BIC). With ``refine`` (the EM's other starts), ``em`` is its first start alone and ``refine`` runs
    only for the K whose BIC is within ``REFINE_MARGIN`` states' penalty of the lowest; each K keeps its
    lower BIC. The other starts lowered the chosen K's BIC by at most 0.7 states' penalty on 168 frame
    models of the thesis tasks, so K is the one of all starts at every K, for half the EM runs.
    """
    n, D = Z.shape
    effective = n if groups is None else n / autocorrelation_time(Z, groups, time_column)
    k_max = min(max_components, len(np.unique(Z, axis=0)))

    def bic(gm: GaussianMixture, K: int) -> float:
        log_likelihood = float(gm.score(Z)) * n - n * log_scale  # in the data's units
        return -2.0 * effective / n * log_likelihood + n_parameters(K, D) * np.log(effective)

    scores = {K: bic(em(Z, K), K) for K in range(1, k_max + 1)}
    if refine is not None:
        margin = max(REFINE_MARGIN * (n_parameters(2, D) - n_parameters(1, D)) * np.log(effective), 0.0)
        lowest = min(scores.values())
        for K in [K for K, score in scores.items() if score - lowest <= margin]:
            scores[K] = min(scores[K], bic(refine(Z, K), K))
    return scores


def heldout_scores(
    em: FitEM, Z: np.ndarray, groups: np.ndarray, max_components: int, log_scale: float
) -> dict[int, float]:
    """Mean log-likelihood per sample of left-out demonstrations (up to 5 folds) for each K.

    Demonstrations are dealt round-robin into the folds; with a single demonstration, samples are.
    """
    labels = np.unique(groups, return_inverse=True)[1]
    folds = labels % HELDOUT_FOLDS if labels.max() >= 1 else np.arange(len(Z)) % HELDOUT_FOLDS
    folds = np.unique(folds, return_inverse=True)[1]
    n_folds = folds.max() + 1
    k_max = min([max_components] + [len(np.unique(Z[folds != f], axis=0)) for f in range(n_folds)])
    return {
        K: float(np.mean([em(Z[folds != f], K).score(Z[folds == f]) for f in range(n_folds)]) - log_scale)
        for K in range(1, k_max + 1)
    }
