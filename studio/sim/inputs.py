"""Validation of the numbers a :class:`~studio.sim.world.World` is given."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from studio.exceptions import InvalidInput


def finite(value: npt.ArrayLike, name: str, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape`` with finite entries, else :class:`InvalidInput` naming it."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name}: {value!r} is not numeric", field=name) from None
    if array.shape != shape:
        raise InvalidInput(f"{name}: shape {array.shape}, expected {shape}", field=name)
    if not np.all(np.isfinite(array)):
        raise InvalidInput(f"{name}: non-finite value in {array.tolist()}", field=name)
    return array


def joint_trajectory(
    value: npt.ArrayLike, dt: float, lower: np.ndarray, upper: np.ndarray, timestep: float
) -> np.ndarray:
    """A joint trajectory (T >= 2, n) inside the joint limits ``lower``, ``upper`` (n,) [rad], sampled
    every ``dt`` >= ``timestep`` [s]; else :class:`InvalidInput` naming the field."""
    q = finite(value, "joint_trajectory", np.shape(value))
    if q.ndim != 2 or q.shape[1] != len(lower) or q.shape[0] < 2:
        raise InvalidInput(
            f"joint_trajectory: shape {q.shape}, expected (T >= 2, {len(lower)})", field="joint_trajectory"
        )
    if not np.isfinite(dt) or dt < timestep:
        raise InvalidInput(f"dt: {dt!r}, expected a number >= {timestep} s", field="dt")
    if np.any(q < lower - 1e-6) or np.any(q > upper + 1e-6):
        raise InvalidInput("joint_trajectory: outside the joint limits", field="joint_trajectory")
    return q
