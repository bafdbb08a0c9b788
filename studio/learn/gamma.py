"""The two-step search for the global minimum of H(gamma) over [0, 1] (3.34)-(3.40).

Step 1 walks gamma from delta to 1 - delta with the adaptive step beta / sqrt(|dH/dgamma|) (3.36, errata:
absolute value) and notes every place where the central-difference slope (3.34) turns from negative to
positive: the secant estimate of the zero (3.37) and the curvature Lambda there (3.38). Step 2 runs a gradient
descent in each such basin at once, with the rate rho = mu / Lambda^2 (3.39)-(3.40) capped at the Newton rate
1 / Lambda and kept inside the basin's bracket. The ends gamma = 0 and 1 are candidates too (a monotone H has
its minimum there).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from studio.exceptions import InvalidInput


@dataclass(frozen=True)
class GammaSearch:
    """Result of :func:`search_gamma`.

    Attributes
    ----------
    gamma, cost : float
        gamma* and H(gamma*), the lowest cost explored.
    explored_gamma, explored_cost : ndarray of shape (E,)
        Every gamma where H was evaluated and its cost, sorted by gamma (the curve of fig. 3.6).
    zeros : ndarray of shape (Z,)
        The minima located by step 1 (3.37), before the descent.
    minima : ndarray of shape (Z,)
        Where each basin's descent ended.
    """

    gamma: float
    cost: float
    explored_gamma: np.ndarray
    explored_cost: np.ndarray
    zeros: np.ndarray
    minima: np.ndarray


def search_gamma(
    cost: Callable[[np.ndarray], np.ndarray],
    *,
    delta: float = 1e-3,
    beta: float = 0.03,
    mu: float = 10.0,
    step_max: float = 0.1,
    max_descent: int = 30,
    tol: float = 1e-4,
) -> GammaSearch:
    """Global minimum of H(gamma) on [0, 1] by zero-finding of dH/dgamma then descent per basin (3.34)-(3.40).

    Parameters
    ----------
    cost : callable
        H, vectorised: an array of gammas (B,) -> costs (B,). Values must be finite.
    delta : float
        Half-width of the central difference (3.34) and first gamma.
    beta : float
        Step scale of (3.36).
    mu : float
        Descent constant of (3.40).
    step_max : float
        Largest step of step 1 (where dH/dgamma is near 0); the smallest is 2 delta.
    max_descent : int
        Iterations of step 2.
    tol : float
        Step 2 stops in a basin when its step is below tol.
    """
    if not 0 < delta < 0.05 or beta <= 0 or mu <= 0 or not 2 * delta < step_max <= 0.5:
        raise InvalidInput(
            "search_gamma needs 0 < delta < 0.05, beta > 0, mu > 0 and 2 delta < step_max <= 0.5",
            field="delta",
        )
    seen_g: list[np.ndarray] = []
    seen_h: list[np.ndarray] = []

    def slope(g: np.ndarray) -> np.ndarray:
        points = np.concatenate([g - delta, g + delta])
        h = np.asarray(cost(points), dtype=float)
        if not np.all(np.isfinite(h)):
            raise InvalidInput("the cost H(gamma) returned a non-finite value", field="cost")
        seen_g.append(points)
        seen_h.append(h)
        return (h[g.size :] - h[: g.size]) / (2 * delta)  # (3.34)

    zeros, curvatures, brackets = [], [], []
    gamma, prev_gamma, prev_slope = delta, None, None
    while True:
        s = float(slope(np.array([gamma]))[0])
        if prev_slope is not None and prev_slope < 0 < s:
            zeros.append((prev_slope * gamma - s * prev_gamma) / (prev_slope - s))  # (3.37)
            curvatures.append((s - prev_slope) / (gamma - prev_gamma))  # (3.38), dJ read as dH
            brackets.append((prev_gamma, gamma))
        if gamma >= 1 - delta:
            break
        step = np.clip(beta / np.sqrt(max(abs(s), 1e-12)), 2 * delta, step_max)  # (3.36)
        prev_gamma, prev_slope = gamma, s
        gamma = min(gamma + step, 1 - delta)

    minima = np.array(zeros, dtype=float)
    if minima.size:
        lam = np.array(curvatures)
        rho = np.minimum(mu / lam**2, 1.0 / lam)  # (3.40), capped at the Newton rate
        lo, hi = np.array(brackets).T
        active = np.ones(minima.size, dtype=bool)
        for _ in range(max_descent):
            step = rho[active] * -slope(minima[active])  # (3.39)
            new = np.clip(minima[active] + step, lo[active], hi[active])
            moved = np.abs(new - minima[active])
            minima[active] = new
            active[np.flatnonzero(active)[moved < tol]] = False
            if not active.any():
                break
        final = np.asarray(cost(minima), dtype=float)
        seen_g.append(minima.copy())
        seen_h.append(final)
    # The ends 0 and 1 are among the explored points: gamma - delta of the first, gamma + delta of the last.
    g_all, h_all = np.concatenate(seen_g), np.concatenate(seen_h)
    order = np.argsort(g_all, kind="stable")
    g_all, h_all = g_all[order], h_all[order]
    best = int(np.argmin(h_all))
    return GammaSearch(
        gamma=float(g_all[best]),
        cost=float(h_all[best]),
        explored_gamma=g_all,
        explored_cost=h_all,
        zeros=np.array(zeros, dtype=float),
        minima=minima,
    )
