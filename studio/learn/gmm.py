"""Gaussian Mixture Model of demonstrations, (3.18)-(3.21), fitted by EM (scikit-learn) on standardised data.

Samples are rows ``[t, xi]`` (time in column 0 by convention). The number of states K is given, or chosen
by :mod:`studio.learn.selection`; EM runs are :func:`studio.learn.em.best_of_em`. The estimator follows
scikit-learn (``fit(X, y=None)``, ``score``, ``get_params``, ``n_features_in_``) without importing it until
EM runs, and saves to JSON (:meth:`GMM.save`, :meth:`GMM.load`).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from functools import partial
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput, ModelError, NotFittedError
from studio.learn.em import best_of_em
from studio.learn.estimator import Estimator
from studio.learn.gaussian import check_samples as _check_samples
from studio.learn.gaussian import log_gaussian, precision_cholesky
from studio.learn.gaussian import n_parameters as _n_parameters
from studio.learn.gmm_input import check_mixture, check_params, stack_demonstrations
from studio.learn.selection import bic_scores, heldout_scores, subsample_demonstrations

if TYPE_CHECKING:
    from sklearn.mixture import GaussianMixture

SCHEMA_VERSION = 1
__all__ = ["GMM", "SCHEMA_VERSION", "log_gaussian", "precision_cholesky"]


class GMM(Estimator):
    """Gaussian Mixture Model p(v) = sum_k pi_k N(v; mu_k, Sigma_k) of (3.18)-(3.19), full covariances.

    Parameters
    ----------
    n_components : int or "auto", default="auto"
        Number of states K, or "auto" to choose K in 1..max_components.
    max_components : int, default=10
        Largest K tried by "auto".
    selection : {"bic", "heldout"}, default="bic"
        "bic": minimum BIC on data subsampled to `samples_per_demo` points per demonstration; "heldout":
        maximum mean log-likelihood of left-out demonstrations (up to 5 folds).
    n_init : int, default=3
        EM runs: the first starts from K equal time slices (when `time_column` is set), the others from
        k-means++ seeds; the one with the highest likelihood is kept. The BIC scan runs the others only
        near the lowest BIC (:func:`studio.learn.selection.bic_scores`).
    reg_covar : float, default=1e-3
        Added to the diagonal of every covariance, in standardised units (data scaled to unit variance).
    time_column : int or None, default=0
        Column holding time, used for the time-binned initialisation, the minimum time variance (a quarter of
        a time slice's standard deviation) and to find demonstrations (time restarts) when none are given.
    samples_per_demo : int, default=30
        Points per demonstration kept (evenly spaced) for model selection.
    max_iter, tol : int, float
        EM limits, as in scikit-learn.
    random_state : int, default=0
        Seed of the k-means++ initialisations.

    Attributes
    ----------
    priors_ : ndarray of shape (K,)
    means_ : ndarray of shape (K, D)
    covariances_ : ndarray of shape (K, D, D)
        In the units of the data.
    n_components_ : int
    bic_ : dict[int, float]
        BIC of each K evaluated (on the selection data); for a given K, of the final model on the data.
    heldout_ : dict[int, float]
        Mean held-out log-likelihood per sample for each K (selection "heldout" only, else empty).
    converged_ : bool

    Examples
    --------
    >>> t = np.tile(np.linspace(0, 1, 50), 4)
    >>> X = np.column_stack([t, np.sin(np.pi * t)])
    >>> GMM(3).fit(X).n_components_
    3
    """

    def __init__(
        self,
        n_components: int | Literal["auto"] = "auto",
        *,
        max_components: int = 10,
        selection: Literal["bic", "heldout"] = "bic",
        n_init: int = 3,
        reg_covar: float = 1e-3,
        time_column: int | None = 0,
        samples_per_demo: int = 30,
        max_iter: int = 100,
        tol: float = 1e-3,
        random_state: int = 0,
    ) -> None:
        self.n_components = n_components
        self.max_components = max_components
        self.selection = selection
        self.n_init = n_init
        self.reg_covar = reg_covar
        self.time_column = time_column
        self.samples_per_demo = samples_per_demo
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state

    # ------------------------------------------------------------------ fitting
    def fit(self, X: ArrayLike, y: None = None, *, groups: ArrayLike | None = None) -> GMM:
        """Fit the mixture by EM.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Samples, finite, at least 2.
        y : ignored
            Accepted for scikit-learn's API (the mixture is unsupervised).
        groups : array-like of shape (n_samples,), optional
            Demonstration index of each sample. Default: a new demonstration where time decreases (when
            `time_column` is set), else every sample is independent.

        Returns
        -------
        self : GMM
        """
        X = _check_samples(X)
        check_params(self, X.shape[1])
        if groups is None:
            groups = self._infer_groups(X)
        groups = np.asarray(groups)
        if groups.shape != (X.shape[0],):
            raise InvalidInput(f"groups must have shape ({X.shape[0]},), got {groups.shape}", field="groups")
        center = X.mean(axis=0)
        scale = X.std(axis=0)
        scale[scale <= 1e-12 * np.maximum(1.0, np.abs(center))] = 1.0
        Z = (X - center) / scale
        n_distinct = len(np.unique(Z, axis=0))
        if self.n_components == "auto":
            K = self._select(Z, groups, float(np.log(scale).sum()))
        else:
            K = int(self.n_components)
            if K > X.shape[0]:
                raise InvalidInput(
                    f"n_components={K} exceeds the {X.shape[0]} samples: accepted range 1..{n_distinct}",
                    field="n_components",
                )
            if K > n_distinct:
                raise ModelError(
                    f"n_components={K} is larger than the data allow: accepted range 1..{n_distinct} "
                    "(the number of distinct samples)"
                )
            self.bic_ = {}
            self.heldout_ = {}
        best = self._em(Z, K)
        if not best.converged_:
            from sklearn.exceptions import ConvergenceWarning

            warnings.warn(
                f"EM did not converge in max_iter={self.max_iter} iterations (K={K}); "
                "increase max_iter or tol, see converged_",
                ConvergenceWarning,
                stacklevel=2,
            )
        covariances = best.covariances_.copy()
        if self.time_column is not None:  # Minimum time variance: a quarter of one time slice's std.
            c = self.time_column
            covariances[:, c, c] = np.maximum(covariances[:, c, c], (0.25 / K) ** 2)
        self.priors_ = best.weights_ / best.weights_.sum()
        self.means_ = best.means_ * scale + center
        self.covariances_ = covariances * scale[:, None] * scale[None, :]
        self.n_components_ = K
        self.n_features_in_ = X.shape[1]
        self.converged_ = bool(best.converged_)
        if self.n_components != "auto":
            self.bic_ = {
                K: float(-2.0 * self.score_samples(X).sum() + _n_parameters(K, X.shape[1]) * np.log(len(X)))
            }
        return self

    def fit_demonstrations(
        self,
        t: ArrayLike | None,
        trajectories: Sequence[ArrayLike] | Sequence[tuple[ArrayLike, ArrayLike]],
    ) -> GMM:
        """Fit on demonstrations stacked as samples ``[t, xi]``.

        Parameters
        ----------
        t : array-like of shape (T,) or None
            Common time base [s]; None when each item of `trajectories` is a pair ``(t_i, xi_i)``.
        trajectories : list of array-like of shape (T, d), or list of pairs ((T_i,), (T_i, d))

        Returns
        -------
        self : GMM
        """
        X, groups = stack_demonstrations(t, trajectories)
        return self.fit(X, groups=groups)

    # ---------------------------------------------------------------- inference
    def score_samples(self, X: ArrayLike) -> np.ndarray:
        """Log-likelihood log p(v) of each sample, (3.18), shape (n_samples,)."""
        from scipy.special import logsumexp  # 0.3 s to import: not at the server's start-up

        self._check_fitted()
        X = _check_samples(X, minimum=1)
        if X.shape[1] != self.means_.shape[1]:
            raise InvalidInput(
                f"X has {X.shape[1]} features, but GMM is expecting {self.means_.shape[1]} features as input",
                field="X",
            )
        chol, log_det = precision_cholesky(self.covariances_)
        log_p = log_gaussian(X, self.means_, chol, log_det) + np.log(self.priors_)
        return logsumexp(log_p, axis=1)

    def score(self, X: ArrayLike, y: None = None) -> float:
        """Mean log-likelihood per sample (``y`` ignored, as in scikit-learn)."""
        return float(self.score_samples(X).mean())

    # ------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe description (lists and scalars) that :meth:`from_dict` restores exactly."""
        self._check_fitted()
        return {
            "schema_version": SCHEMA_VERSION,
            "type": "GMM",
            "params": self.get_params(),
            "priors": self.priors_.tolist(),
            "means": self.means_.tolist(),
            "covariances": self.covariances_.tolist(),
            "n_components": self.n_components_,
            "bic": {str(k): v for k, v in self.bic_.items()},
            "heldout": {str(k): v for k, v in self.heldout_.items()},
            "converged": self.converged_,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GMM:
        """Rebuild a fitted model written by :meth:`to_dict`."""
        if data.get("schema_version") != SCHEMA_VERSION or data.get("type") != "GMM":
            raise InvalidInput(
                f"schema_version must be {SCHEMA_VERSION} and type 'GMM', got "
                f"{data.get('schema_version')!r}, {data.get('type')!r}",
                field="schema_version",
            )
        model = cls.from_parameters(data["priors"], data["means"], data["covariances"], **data["params"])
        model.bic_ = {int(k): float(v) for k, v in data["bic"].items()}
        model.heldout_ = {int(k): float(v) for k, v in data["heldout"].items()}
        model.converged_ = bool(data["converged"])
        return model

    @classmethod
    def from_parameters(
        cls, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike, **params: Any
    ) -> GMM:
        """A fitted model from given priors (K,), means (K, D) and covariances (K, D, D) (checked SPD)."""
        priors, means, covariances = check_mixture(priors, means, covariances)
        K, D = means.shape
        model = cls(**{"n_components": K, **params})
        model.priors_, model.means_, model.covariances_ = priors, means, covariances
        model.n_components_, model.n_features_in_ = K, D
        model.bic_, model.heldout_, model.converged_ = {}, {}, True
        return model

    # ------------------------------------------------------------------ private
    def _check_fitted(self) -> None:
        if not hasattr(self, "means_"):
            raise NotFittedError(
                "this GMM is not fitted yet: call fit(X) or fit_demonstrations(t, trajectories)"
            )

    def _infer_groups(self, X: np.ndarray) -> np.ndarray:
        if self.time_column is None:
            return np.arange(len(X))
        return np.concatenate([[0], np.cumsum(np.diff(X[:, self.time_column]) < 0)])

    def _em(self, Z: np.ndarray, K: int, starts: range | None = None) -> GaussianMixture:
        """Best of the EM runs `starts` (default: all `n_init`) on standardised data Z."""
        starts = range(self.n_init) if starts is None else starts
        return best_of_em(
            Z,
            K,
            n_init=starts.stop,
            reg_covar=self.reg_covar,
            max_iter=self.max_iter,
            tol=self.tol,
            time_column=self.time_column,
            random_state=self.random_state,
            first_start=starts.start,
        )

    def _select(self, Z: np.ndarray, groups: np.ndarray, log_scale: float) -> int:
        """K by BIC or held-out likelihood on `samples_per_demo` points per demonstration."""
        keep = subsample_demonstrations(groups, self.samples_per_demo)
        if self.selection == "bic":  # The first EM start at every K, the others near the lowest BIC.
            first = partial(self._em, starts=range(1))
            rest = partial(self._em, starts=range(1, self.n_init)) if self.n_init > 1 else None
            self.bic_ = bic_scores(
                first, Z[keep], self.max_components, log_scale, groups[keep], self.time_column, rest
            )
            self.heldout_ = {}
            return min(self.bic_, key=self.bic_.get)
        self.heldout_ = heldout_scores(self._em, Z[keep], groups[keep], self.max_components, log_scale)
        self.bic_ = {}
        return max(self.heldout_, key=self.heldout_.get)
