"""Gaussian Mixture Regression (3.22)-(3.24) and the product of Gaussians across frames (thesis 5.2.2).

The conditional of a GMM on any split of its dimensions (time -> positions, time -> velocities, positions and
velocities -> accelerations) is again a mixture. For every input x and component k:

    h_k(x) = pi_k N(x; mu_k,i, S_k,ii) / sum_j pi_j N(x; mu_j,i, S_j,ii)       (3.23, in log space)
    xi^_k(x) = mu_k,o + S_k,oi S_k,ii^-1 (x - mu_k,i)                        (3.22)
    S^_k = S_k,oo - S_k,oi S_k,ii^-1 S_k,io                                  (3.24, corrected)

The mean is sum_k h_k xi^_k; since h_k does not depend on mu_k,o, d mean / d mu_k,o = h_k(x) I exactly.
"""

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput, ModelError
from studio.learn.gmm import GMM, log_gaussian, precision_cholesky

_COVARIANCES = ("moment", "thesis")


@dataclass(frozen=True)
class GMRResult:
    """Conditional distribution at every input.

    Attributes
    ----------
    mean : ndarray of shape (T, o)
        Expected output (3.22).
    covariance : ndarray of shape (T, o, o)
        Symmetric positive definite conditional covariance.
    responsibilities : ndarray of shape (T, K)
        h_k (3.23), rows sum to 1; also d mean_t / d mu_k,o (times the identity).
    """

    mean: np.ndarray
    covariance: np.ndarray
    responsibilities: np.ndarray


class ConditionalGMM:
    """GMR precomputed for one split of a fitted GMM: gains, conditional covariances and input Choleskys.

    Parameters
    ----------
    gmm : GMM
        Fitted model.
    in_idx, out_idx : sequence of int
        Input and output dimensions (disjoint, non-empty).
    """

    def __init__(self, gmm: GMM, in_idx: Sequence[int], out_idx: Sequence[int]) -> None:
        if not hasattr(gmm, "means_"):
            raise ModelError("the GMM is not fitted yet: call fit(X) or fit_demonstrations(t, trajectories)")
        D = gmm.means_.shape[1]
        i, o = np.asarray(in_idx, dtype=int).ravel(), np.asarray(out_idx, dtype=int).ravel()
        if len(i) == 0 or len(o) == 0 or len(np.unique(np.r_[i, o])) != len(i) + len(o):
            raise InvalidInput("in_idx and out_idx must be non-empty and disjoint", field="in_idx")
        if np.any(np.r_[i, o] < 0) or np.any(np.r_[i, o] >= D):
            raise InvalidInput(f"in_idx and out_idx must lie in 0..{D - 1}", field="in_idx")
        S = gmm.covariances_
        S_ii, S_oi, S_oo = S[:, i[:, None], i], S[:, o[:, None], i], S[:, o[:, None], o]
        self.in_idx, self.out_idx = i, o
        self.mean_in = gmm.means_[:, i]  # (K, i)
        self.mean_out = gmm.means_[:, o]  # (K, o)
        self.gain_t = np.linalg.solve(S_ii, np.swapaxes(S_oi, 1, 2))  # (S_oi S_ii^-1)^T, (K, i, o)
        cond = S_oo - np.einsum("kio,kpi->kop", self.gain_t, S_oi)  # Schur complement (3.24), (K, o, o)
        self.covariance = 0.5 * (cond + np.swapaxes(cond, 1, 2))
        self.chol_inv, self.log_det = precision_cholesky(S_ii)
        self.log_prior = np.log(gmm.priors_)

    def predict(self, x_in: ArrayLike, *, covariance: Literal["moment", "thesis"] = "moment") -> GMRResult:
        """Conditional mean, covariance and responsibilities at each input.

        Parameters
        ----------
        x_in : array-like of shape (T, i), or (T,) for a single input dimension
        covariance : {"moment", "thesis"}, default="moment"
            "moment": exact moment matching sum_k h_k (S^_k + xi^_k xi^_k^T) - xi^ xi^^T;
            "thesis": sum_k h_k^2 S^_k of (3.24) (an approximation).

        Returns
        -------
        GMRResult
        """
        x = np.asarray(x_in, dtype=float)
        x = x[:, None] if x.ndim == 1 else x
        if x.ndim != 2 or x.shape[1] != len(self.in_idx):
            raise InvalidInput(f"x_in must have shape (T, {len(self.in_idx)}), got {x.shape}", field="x_in")
        if not np.all(np.isfinite(x)):
            raise InvalidInput("x_in must be finite (no NaN or inf)", field="x_in")
        if covariance not in _COVARIANCES:
            raise InvalidInput(
                f"covariance must be one of {_COVARIANCES}, got {covariance!r}", field="covariance"
            )
        diff = (x[None] - self.mean_in[:, None, :]).transpose(1, 0, 2)  # (T, K, i)
        log_h = log_gaussian(x, self.mean_in, self.chol_inv, self.log_det) + self.log_prior  # (T, K)
        h = np.exp(log_h - log_h.max(axis=1, keepdims=True))  # Max-shift: the largest term is 1, no 0/0.
        h /= h.sum(axis=1, keepdims=True)
        xi_k = self.mean_out + np.matmul(diff[..., None, :], self.gain_t)[..., 0, :]  # (T, K, o)
        mean = np.matmul(h[:, None, :], xi_k)[:, 0, :]  # (T, o)
        K, o = self.covariance.shape[:2]
        if covariance == "moment":
            spread = np.sqrt(h)[..., None] * (xi_k - mean[:, None, :])  # (T, K, o)
            within = (h @ self.covariance.reshape(K, o * o)).reshape(-1, o, o)  # sum_k h_k S^_k
            cov = within + np.swapaxes(spread, 1, 2) @ spread  # + spread of the xi^_k around the mean
        else:
            cov = (h**2 @ self.covariance.reshape(K, o * o)).reshape(-1, o, o)
        return GMRResult(mean, 0.5 * (cov + np.swapaxes(cov, 1, 2)), h)


def condition(gmm: GMM, in_idx: Sequence[int], out_idx: Sequence[int]) -> ConditionalGMM:
    """Precompute GMR of `gmm` for inputs `in_idx` and outputs `out_idx`; call ``.predict(x_in)``."""
    return ConditionalGMM(gmm, in_idx, out_idx)


def gmr(
    gmm: GMM,
    x_in: ArrayLike,
    in_idx: Sequence[int],
    out_idx: Sequence[int],
    *,
    covariance: Literal["moment", "thesis"] = "moment",
) -> GMRResult:
    """Gaussian Mixture Regression (3.22)-(3.24) of `out_idx` given `x_in` on `in_idx`.

    Examples
    --------
    >>> model = GMM.from_parameters([1.0], [[0.0, 1.0]], [[[1.0, 0.5], [0.5, 1.0]]])
    >>> gmr(model, np.array([2.0]), [0], [1]).mean
    array([[2.]])
    """
    return ConditionalGMM(gmm, in_idx, out_idx).predict(x_in, covariance=covariance)


def transform_gaussians(
    means: ArrayLike, covariances: ArrayLike, A: ArrayLike, b: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Express Gaussians of frame j in the world: mu = A mu + b, S = A S A^T (Calinon 2016).

    Parameters
    ----------
    means : array-like of shape (..., D)
    covariances : array-like of shape (..., D, D)
    A : array-like of shape (D, D)
        For time-indexed data, blkdiag(1, R_j) with R_j the frame's rotation.
    b : array-like of shape (D,)
        For time-indexed data, [0, o_j] with o_j the frame's origin.
    """
    A, b = np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    means, covariances = np.asarray(means, dtype=float), np.asarray(covariances, dtype=float)
    return means @ A.T + b, A @ covariances @ A.T


def product_of_gaussians(
    means: Sequence[ArrayLike], covariances: Sequence[ArrayLike]
) -> tuple[np.ndarray, np.ndarray]:
    """Product of Gaussians across frames, per component or time step (thesis 5.2.2; Calinon 2016).

    S = (sum_j S_j^-1)^-1 and mu = S sum_j S_j^-1 mu_j.

    Parameters
    ----------
    means : list over frames of array-like of shape (K, D)
    covariances : list over frames of array-like of shape (K, D, D)

    Returns
    -------
    mean : ndarray of shape (K, D)
    covariance : ndarray of shape (K, D, D)
    """
    if len(means) == 0 or len(means) != len(covariances):
        raise InvalidInput("means and covariances must be non-empty lists of equal length", field="means")
    precisions = [np.linalg.inv(np.asarray(S, dtype=float)) for S in covariances]
    cov = np.linalg.inv(sum(precisions))
    weighted = sum(
        np.einsum("...ij,...j->...i", P, np.asarray(m, dtype=float))
        for P, m in zip(precisions, means, strict=True)
    )
    return np.einsum("...ij,...j->...i", cov, weighted), 0.5 * (cov + np.swapaxes(cov, -1, -2))
