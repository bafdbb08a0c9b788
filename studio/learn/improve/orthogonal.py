"""Orthogonal arrays of strength 2 for the extended Taguchi method (thesis 4.7.1, table A.1).

Levels are coded 0, 1, 2 (0, 1 for a 2-level column). L9, L27 and L81 are Rao-Hamming arrays; L18 = OA(18;
2^1 3^7) and L54 = OA(54; 2^1 3^25) come from difference schemes developed over GF(3) (algorithms.md).
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np

from studio.exceptions import InvalidInput

_D6 = np.array(
    [
        [0, 0, 0, 0, 0, 0],
        [0, 0, 1, 1, 2, 2],
        [0, 1, 0, 2, 1, 2],
        [0, 1, 2, 0, 2, 1],
        [0, 2, 1, 2, 0, 1],
        [0, 2, 2, 1, 1, 0],
    ]
)
"""Difference scheme D(6, 6, 3): the difference of any two columns shows each element of GF(3) twice."""

ARRAYS: tuple[str, ...] = ("L9", "L18", "L27", "L54", "L81")


def rao_hamming(p: int) -> np.ndarray:
    """OA(3^p; 3^((3^p - 1)/2)): rows all u in GF(3)^p, one column per 1-D subspace a, entry u.a mod 3."""
    rows = np.array(list(itertools.product(range(3), repeat=p)))  # (3^p, p)
    columns = [a for a in itertools.product(range(3), repeat=p) if any(a) and a[np.flatnonzero(a)[0]] == 1]
    return rows @ np.array(columns).T % 3


def _develop(scheme: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Develop a difference scheme D(r, c, 3) over GF(3): rows D[i] + g, (3 r, c), and the row index i."""
    r = len(scheme)
    developed = np.concatenate([(scheme + g) % 3 for g in range(3)])
    return developed, np.tile(np.arange(r), 3)


def _l18() -> np.ndarray:
    """OA(18; 2^1 3^7): D(6,6,3) developed is OA(18; 6^1 3^6); its 6-level factor i becomes (i//3, i%3)."""
    developed, i = _develop(_D6)
    return np.column_stack([i // 3, i % 3, developed])


def _l54() -> np.ndarray:
    """OA(54; 2^1 3^25): D(18,18,3) = D(6,6,3) Kronecker-summed with the GF(3) multiplication table, developed
    over GF(3) (OA(54; 18^1 3^18)), then the 18-level factor replaced by the rows of L18."""
    multiplication = np.outer(np.arange(3), np.arange(3)) % 3  # D(3, 3, 3)
    d18 = (_D6[:, None, :, None] + multiplication[None, :, None, :]) % 3  # (a, c, b, d)
    developed, i = _develop(d18.reshape(18, 18))
    return np.column_stack([_l18()[i], developed])


@cache
def _build(name: str) -> np.ndarray:
    builders = {"L9": lambda: rao_hamming(2), "L18": _l18, "L27": lambda: rao_hamming(3), "L54": _l54,
                "L81": lambda: rao_hamming(4)}  # fmt: skip
    array = builders[name]()
    array.setflags(write=False)
    return array


def orthogonal_array(name: str) -> np.ndarray:
    """The array ``name`` (one of :data:`ARRAYS`), shape (rows, columns), read-only."""
    if name not in ARRAYS:
        raise InvalidInput(f"orthogonal array must be one of {ARRAYS}, got {name!r}", field="array")
    return _build(name)


def three_level_columns(array: np.ndarray) -> np.ndarray:
    """Indices of the columns of ``array`` that have three levels."""
    return np.flatnonzero(array.max(axis=0) == 2)


def smallest_array(n_params: int) -> str:
    """Name of the smallest array of :data:`ARRAYS` with at least ``n_params`` 3-level columns."""
    for name in ARRAYS:
        if len(three_level_columns(orthogonal_array(name))) >= n_params:
            return name
    raise InvalidInput(f"at most 40 parameters fit the largest array L81, got {n_params}", field="n_params")


def strength(array: np.ndarray) -> int:
    """2 if every pair of columns shows each of its level pairs equally often, else 1 (or 0 if unbalanced)."""
    array = np.asarray(array)
    levels = array.max(axis=0) + 1
    for j in range(array.shape[1]):
        if len(set(np.bincount(array[:, j], minlength=levels[j]))) != 1:
            return 0
    for j, k in itertools.combinations(range(array.shape[1]), 2):
        counts = np.bincount(array[:, j] * levels[k] + array[:, k], minlength=levels[j] * levels[k])
        if len(set(counts)) != 1:
            return 1
    return 2
