"""PCA latent space of one frame of reference (3.48)-(3.50), its dimension chosen automatically (table 3.1).

The data of a frame (joint angles theta, hand path x, hand-object vector y, or their velocities) are written
xi = A zeta + m: the columns of A are the principal directions, zeta the latent coordinates. The thesis refers
to Calinon & Billard (2005) for the choice of dimension and states no criterion; here it is the smallest
number of directions that explains a given fraction of the variance (98 % by default).
"""

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput, ModelError

SCHEMA_VERSION = 1


class LatentSpace:
    """Principal component projection xi = A zeta + m of (3.48).

    Parameters
    ----------
    variance_explained : float, default=0.98
        Keep the smallest number of directions whose variance ratios sum to at least this, in (0, 1].
    n_components : int or None, default=None
        Fixed latent dimension instead of the automatic one.
    center : bool, default=True
        Subtract the mean; False writes xi = A zeta exactly as (3.48) does for velocities (then mean_ = 0).

    Attributes
    ----------
    mean_ : ndarray of shape (D,)
    components_ : ndarray of shape (D, d)
        The matrix A of (3.48), orthonormal columns with the largest entry of each column positive.
    explained_variance_ : ndarray of shape (d,)
    explained_variance_ratio_ : ndarray of shape (d,)
    n_components_ : int

    Examples
    --------
    >>> X = np.random.default_rng(0).normal(size=(100, 2)) @ np.eye(2, 5)
    >>> LatentSpace().fit(X).n_components_
    2
    """

    def __init__(
        self, variance_explained: float = 0.98, *, n_components: int | None = None, center: bool = True
    ):
        self.variance_explained = variance_explained
        self.n_components = n_components
        self.center = center

    def fit(self, X: ArrayLike) -> "LatentSpace":
        """Fit the principal directions of samples X of shape (n_samples, D), at least 2 finite samples."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or len(X) < 2:
            raise InvalidInput(f"X must have shape (n_samples >= 2, D), got {X.shape}", field="X")
        if not np.all(np.isfinite(X)):
            raise InvalidInput("X must be finite (no NaN or inf)", field="X")
        if not 0.0 < self.variance_explained <= 1.0:
            raise InvalidInput(
                f"variance_explained must be in (0, 1], got {self.variance_explained}",
                field="variance_explained",
            )
        D = X.shape[1]
        if self.n_components is not None and not 1 <= self.n_components <= D:
            raise InvalidInput(
                f"n_components must be None or in 1..{D}, got {self.n_components}", field="n_components"
            )
        mean = X.mean(axis=0) if self.center else np.zeros(D)
        _, singular, Vt = np.linalg.svd(X - mean, full_matrices=False)
        variance = singular**2 / (len(X) - 1)
        total = variance.sum()
        ratio = variance / total if total > 0 else np.r_[1.0, np.zeros(len(variance) - 1)]
        if self.n_components is not None:
            d = self.n_components
        else:  # Smallest d with cumulative ratio >= threshold (a tolerance absorbs rounding at 100 %).
            d = int(np.searchsorted(np.cumsum(ratio), self.variance_explained - 1e-12) + 1)
        A = Vt[:d].T
        A = A * np.sign(A[np.argmax(np.abs(A), axis=0), np.arange(d)])
        self.mean_, self.components_ = mean, A
        self.explained_variance_, self.explained_variance_ratio_ = variance[:d], ratio[:d]
        self.n_components_ = d
        return self

    def project(self, X: ArrayLike) -> np.ndarray:
        """Latent coordinates zeta = A^T (xi - m), shape (n_samples, d)."""
        self._check_fitted()
        return (np.asarray(X, dtype=float) - self.mean_) @ self.components_

    def reconstruct(self, Z: ArrayLike) -> np.ndarray:
        """Data xi = A zeta + m of (3.48), shape (n_samples, D)."""
        self._check_fitted()
        return np.asarray(Z, dtype=float) @ self.components_.T + self.mean_

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe description that :meth:`from_dict` restores exactly."""
        self._check_fitted()
        return {
            "schema_version": SCHEMA_VERSION,
            "type": "LatentSpace",
            "params": {
                "variance_explained": self.variance_explained,
                "n_components": self.n_components,
                "center": self.center,
            },
            "mean": self.mean_.tolist(),
            "components": self.components_.tolist(),
            "explained_variance": self.explained_variance_.tolist(),
            "explained_variance_ratio": self.explained_variance_ratio_.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "LatentSpace":
        """Rebuild a fitted latent space written by :meth:`to_dict`."""
        if data.get("schema_version") != SCHEMA_VERSION or data.get("type") != "LatentSpace":
            raise InvalidInput(
                f"schema_version must be {SCHEMA_VERSION} and type 'LatentSpace', got "
                f"{data.get('schema_version')!r}, {data.get('type')!r}",
                field="schema_version",
            )
        space = cls(**data["params"])
        space.mean_ = np.asarray(data["mean"], dtype=float)
        space.components_ = np.asarray(data["components"], dtype=float).reshape(len(space.mean_), -1)
        space.explained_variance_ = np.asarray(data["explained_variance"], dtype=float)
        space.explained_variance_ratio_ = np.asarray(data["explained_variance_ratio"], dtype=float)
        space.n_components_ = space.components_.shape[1]
        return space

    def _check_fitted(self) -> None:
        if not hasattr(self, "components_"):
            raise ModelError("this LatentSpace is not fitted yet: call fit(X)")
