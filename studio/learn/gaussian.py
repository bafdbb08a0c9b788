"""Multivariate Gaussian densities of (3.19) for K full covariances at once, and the checks of samples."""

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput, ModelError


def check_samples(X: ArrayLike, minimum: int = 2) -> np.ndarray:
    """``X`` as a finite float array of shape (n_samples, n_features) with at least ``minimum`` rows and
    one column (the messages are those scikit-learn's estimator checks look for)."""
    if hasattr(X, "toarray"):
        raise InvalidInput("X: sparse input is not supported, pass a dense array (X.toarray())", field="X")
    if np.iscomplexobj(X):
        raise InvalidInput("X: Complex data not supported, X must be real", field="X")
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise InvalidInput(f"X must have shape (n_samples, n_features), got {X.shape}", field="X")
    if len(X) < minimum:
        raise InvalidInput(f"X must hold at least {minimum} samples, got n_samples={len(X)}", field="X")
    if X.shape[1] == 0:
        message = f"X has 0 feature(s) (shape={X.shape}) while a minimum of 1 is required."
        raise InvalidInput(message, field="X")
    if not np.all(np.isfinite(X)):
        raise InvalidInput("X must be finite (no NaN or inf)", field="X")
    return X


def n_parameters(K: int, D: int) -> int:
    """Free parameters of a K-state, D-dimensional full-covariance mixture (for the BIC)."""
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
