"""Choice of the number of GMM states K: BIC or held-out likelihood on subsampled demonstrations.

Densely sampled trajectories are autocorrelated and make BIC over-pick K, so both criteria score a few
evenly spaced points per demonstration. Scores are computed on standardised data and reported in the
data's units through ``log_scale`` (the sum of the log standard deviations).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sklearn.mixture import GaussianMixture

SELECTIONS = ("bic", "heldout")
HELDOUT_FOLDS = 5

FitEM = Callable[[np.ndarray, int], "GaussianMixture"]


def subsample_demonstrations(groups: np.ndarray, samples_per_demo: int) -> np.ndarray:
    """Indices of up to `samples_per_demo` evenly spaced samples of each demonstration (group label)."""
    return np.concatenate(
        [
            idx[np.unique(np.linspace(0, len(idx) - 1, min(len(idx), samples_per_demo)).round().astype(int))]
            for idx in (np.flatnonzero(groups == g) for g in np.unique(groups))
        ]
    )


def bic_scores(em: FitEM, Z: np.ndarray, max_components: int, log_scale: float) -> dict[int, float]:
    """BIC of the model fitted by `em` for each K in 1..min(max_components, distinct samples)."""
    k_max = min(max_components, len(np.unique(Z, axis=0)))
    return {K: float(em(Z, K).bic(Z) + 2 * len(Z) * log_scale) for K in range(1, k_max + 1)}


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
