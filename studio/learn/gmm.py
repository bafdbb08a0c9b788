"""Gaussian Mixture Model of demonstrations, (3.18)-(3.21), fitted by EM (scikit-learn) on standardised data.

Samples are rows ``[t, xi]`` (time in column 0 by convention). The number of states K is given, or chosen
by :mod:`studio.learn.selection`; EM runs are :func:`studio.learn.em.best_of_em`.
"""

import warnings
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import logsumexp
from sklearn.base import BaseEstimator
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture

from studio.exceptions import DemonstrationError, InvalidInput, ModelError
from studio.learn.em import best_of_em
from studio.learn.selection import SELECTIONS, bic_scores, heldout_scores, subsample_demonstrations

SCHEMA_VERSION = 1


class GMM(BaseEstimator):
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
        k-means++ seeds; the one with the highest likelihood is kept.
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
    def fit(self, X: ArrayLike, groups: ArrayLike | None = None) -> "GMM":
        """Fit the mixture by EM.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Samples, finite, at least 2.
        groups : array-like of shape (n_samples,), optional
            Demonstration index of each sample. Default: a new demonstration where time decreases (when
            `time_column` is set), else every sample is independent.

        Returns
        -------
        self : GMM
        """
        X = _check_samples(X)
        self._check_params(X.shape[1])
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
    ) -> "GMM":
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
        return self.fit(np.vstack(blocks), groups)

    # ---------------------------------------------------------------- inference
    def score_samples(self, X: ArrayLike) -> np.ndarray:
        """Log-likelihood log p(v) of each sample, (3.18), shape (n_samples,)."""
        self._check_fitted()
        X = _check_samples(X, minimum=1)
        if X.shape[1] != self.means_.shape[1]:
            raise InvalidInput(f"X must have {self.means_.shape[1]} columns, got {X.shape[1]}", field="X")
        chol, log_det = precision_cholesky(self.covariances_)
        log_p = log_gaussian(X, self.means_, chol, log_det) + np.log(self.priors_)
        return logsumexp(log_p, axis=1)

    def score(self, X: ArrayLike) -> float:
        """Mean log-likelihood per sample."""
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
    def from_dict(cls, data: dict[str, Any]) -> "GMM":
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
    ) -> "GMM":
        """A fitted model from given priors (K,), means (K, D) and covariances (K, D, D) (checked SPD)."""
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
        model = cls(**{"n_components": K, **params})
        model.priors_, model.means_, model.covariances_ = priors, means, covariances
        model.n_components_ = K
        model.bic_, model.heldout_, model.converged_ = {}, {}, True
        return model

    # ------------------------------------------------------------------ private
    def _check_fitted(self) -> None:
        if not hasattr(self, "means_"):
            raise ModelError("this GMM is not fitted yet: call fit(X) or fit_demonstrations(t, trajectories)")

    def _check_params(self, n_features: int) -> None:
        K = self.n_components
        if not (K == "auto" or (isinstance(K, int | np.integer) and K >= 1)):
            raise InvalidInput(f"n_components must be an int >= 1 or 'auto', got {K!r}", field="n_components")
        for name in ("max_components", "n_init", "max_iter"):
            if not (isinstance(getattr(self, name), int | np.integer) and getattr(self, name) >= 1):
                raise InvalidInput(f"{name} must be an int >= 1, got {getattr(self, name)!r}", field=name)
        if self.samples_per_demo < 2:
            raise InvalidInput(
                f"samples_per_demo must be >= 2, got {self.samples_per_demo}", field="samples_per_demo"
            )
        if self.selection not in SELECTIONS:
            raise InvalidInput(
                f"selection must be one of {SELECTIONS}, got {self.selection!r}", field="selection"
            )
        if not (self.reg_covar > 0 and self.tol > 0):
            raise InvalidInput("reg_covar and tol must be > 0", field="reg_covar")
        if self.time_column is not None and not 0 <= self.time_column < n_features:
            raise InvalidInput(
                f"time_column must be None or in 0..{n_features - 1}, got {self.time_column}",
                field="time_column",
            )

    def _infer_groups(self, X: np.ndarray) -> np.ndarray:
        if self.time_column is None:
            return np.arange(len(X))
        return np.concatenate([[0], np.cumsum(np.diff(X[:, self.time_column]) < 0)])

    def _em(self, Z: np.ndarray, K: int) -> GaussianMixture:
        """Best of `n_init` EM runs on standardised data Z."""
        return best_of_em(
            Z,
            K,
            n_init=self.n_init,
            reg_covar=self.reg_covar,
            max_iter=self.max_iter,
            tol=self.tol,
            time_column=self.time_column,
            random_state=self.random_state,
        )

    def _select(self, Z: np.ndarray, groups: np.ndarray, log_scale: float) -> int:
        """K by BIC or held-out likelihood on `samples_per_demo` points per demonstration."""
        keep = subsample_demonstrations(groups, self.samples_per_demo)
        if self.selection == "bic":
            self.bic_ = bic_scores(
                self._em, Z[keep], self.max_components, log_scale, groups[keep], self.time_column
            )
            self.heldout_ = {}
            return min(self.bic_, key=self.bic_.get)
        self.heldout_ = heldout_scores(self._em, Z[keep], groups[keep], self.max_components, log_scale)
        self.bic_ = {}
        return max(self.heldout_, key=self.heldout_.get)


def _check_samples(X: ArrayLike, minimum: int = 2) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise InvalidInput(f"X must have shape (n_samples, n_features), got {X.shape}", field="X")
    if len(X) < minimum:
        raise InvalidInput(f"X must hold at least {minimum} samples, got {len(X)}", field="X")
    if not np.all(np.isfinite(X)):
        raise InvalidInput("X must be finite (no NaN or inf)", field="X")
    return X


def _n_parameters(K: int, D: int) -> int:
    return K - 1 + K * D + K * D * (D + 1) // 2


def precision_cholesky(covariances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse Cholesky factors L^-1 (Sigma = L L^T) and log-determinants of (K, D, D) covariances.

    Raises
    ------
    ModelError
        When a covariance is not symmetric positive definite.
    """
    try:
        chol = np.linalg.cholesky(covariances)
    except np.linalg.LinAlgError as error:
        raise ModelError(
            "a covariance is not symmetric positive definite: increase reg_covar, or scale the input data"
        ) from error
    D = covariances.shape[-1]
    chol_inv = np.linalg.solve(chol, np.broadcast_to(np.eye(D), chol.shape))
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=-2, axis2=-1)).sum(axis=-1)
    return chol_inv, log_det


def log_gaussian(X: np.ndarray, means: np.ndarray, chol_inv: np.ndarray, log_det: np.ndarray) -> np.ndarray:
    """log N(x_n; mu_k, Sigma_k) of (3.19) for every sample and component, shape (N, K)."""
    z = np.einsum("kij,nkj->nki", chol_inv, X[:, None, :] - means[None])  # (N, K, D)
    return -0.5 * (np.einsum("nki,nki->nk", z, z) + log_det + means.shape[1] * np.log(2.0 * np.pi))
