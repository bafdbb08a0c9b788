"""Rprop: a bounded update on the sign of the gradient (thesis 4.30-4.31; Riedmiller & Braun 1993)."""

from __future__ import annotations

import numpy as np

from studio.exceptions import InvalidInput


class Rprop:
    r"""Per-parameter step sizes :math:`\Delta^u` adapted on the sign of successive gradients.

    Same sign as last time: :math:`\Delta \leftarrow \min(\eta^+\Delta, \Delta_{max})` and a step
    :math:`\operatorname{sign}(w)\Delta` (4.30-4.31). Sign flipped:
    :math:`\Delta \leftarrow \max(\eta^-\Delta, \Delta_{min})`, no step, and the gradient is remembered as 0.
    A zero gradient leaves the parameter unchanged (the "else" case of 4.30, algorithms.md erratum).
    Every step is at most ``delta_max`` in absolute value.

    Parameters
    ----------
    size : int
        Number of parameters P.
    delta0, delta_min, delta_max : float or ndarray of shape (P,)
        Initial, smallest and largest step, in the parameters' own units (e.g. [rad/s]).
    eta_plus, eta_minus : float, default=1.2, 0.5
        Growth and shrink factors, 0 < eta_minus < 1 < eta_plus.
    """

    def __init__(
        self,
        size: int,
        *,
        delta0: float | np.ndarray = 0.1,
        delta_min: float | np.ndarray = 1e-6,
        delta_max: float | np.ndarray = 1.0,
        eta_plus: float = 1.2,
        eta_minus: float = 0.5,
    ) -> None:
        if not 0.0 < eta_minus < 1.0 < eta_plus:
            raise InvalidInput(
                f"Rprop needs 0 < eta_minus < 1 < eta_plus, got {eta_minus!r}, {eta_plus!r}", field="eta"
            )
        self.delta_min = np.broadcast_to(np.asarray(delta_min, dtype=float), (size,)).copy()
        self.delta_max = np.broadcast_to(np.asarray(delta_max, dtype=float), (size,)).copy()
        if np.any(self.delta_min <= 0) or np.any(self.delta_min > self.delta_max):
            raise InvalidInput("Rprop needs 0 < delta_min <= delta_max", field="delta_max")
        self.delta = np.clip(
            np.broadcast_to(np.asarray(delta0, dtype=float), (size,)), self.delta_min, self.delta_max
        )
        self.eta_plus = eta_plus
        self.eta_minus = eta_minus
        self.previous = np.zeros(size)

    def step(self, gradient: np.ndarray) -> np.ndarray:
        """The update to add to the parameters for the ascent direction ``gradient`` (P,)."""
        gradient = np.asarray(gradient, dtype=float)
        product = gradient * self.previous
        grow = product > 0
        flip = product < 0
        self.delta = np.where(grow, np.minimum(self.delta * self.eta_plus, self.delta_max), self.delta)
        self.delta = np.where(flip, np.maximum(self.delta * self.eta_minus, self.delta_min), self.delta)
        update = np.where(flip, 0.0, np.sign(gradient) * self.delta)
        self.previous = np.where(flip, 0.0, gradient)
        return update
