"""Orthogonal arrays L9, L18, L27, L54, L81 built in code (thesis 4.7.1, table A.1)."""

import itertools

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.improve.orthogonal import (
    ARRAYS,
    orthogonal_array,
    rao_hamming,
    smallest_array,
    strength,
    three_level_columns,
)

SHAPES = {"L9": (9, 4, 4), "L18": (18, 8, 7), "L27": (27, 13, 13), "L54": (54, 26, 25), "L81": (81, 40, 40)}


@pytest.mark.parametrize("name", ARRAYS)
def test_every_array_has_strength_2(name: str) -> None:
    array = orthogonal_array(name)
    assert strength(array) == 2
    # The same check spelled out: every pair of columns shows all level pairs equally often.
    levels = array.max(axis=0) + 1
    for j, k in itertools.combinations(range(array.shape[1]), 2):
        pairs = np.unique(array[:, [j, k]], axis=0, return_counts=True)
        assert len(pairs[0]) == levels[j] * levels[k]
        assert len(set(pairs[1])) == 1


@pytest.mark.parametrize("name", ARRAYS)
def test_shapes_and_level_coding(name: str) -> None:
    rows, columns, three = SHAPES[name]
    array = orthogonal_array(name)
    assert array.shape == (rows, columns)
    assert len(three_level_columns(array)) == three
    assert set(np.unique(array)) <= {0, 1, 2}
    two_level = np.setdiff1d(np.arange(columns), three_level_columns(array))
    assert all(set(np.unique(array[:, j])) == {0, 1} for j in two_level)
    assert len(two_level) == (1 if name in ("L18", "L54") else 0)
    assert len(np.unique(array, axis=0)) == rows  # no repeated run
    assert not array.flags.writeable


def test_rao_hamming_has_one_column_per_line_of_gf3() -> None:
    assert rao_hamming(2).shape == (9, 4)
    assert strength(rao_hamming(5)) == 2


def test_smallest_array_with_enough_three_level_columns() -> None:
    assert [smallest_array(p) for p in (1, 4, 5, 7, 8, 13, 14, 24, 25, 26, 40)] == [
        "L9", "L9", "L18", "L18", "L27", "L27", "L54", "L54", "L54", "L81", "L81",
    ]  # fmt: skip
    with pytest.raises(InvalidInput, match="L81"):
        smallest_array(41)


def test_strength_detects_an_unbalanced_array() -> None:
    array = np.array(orthogonal_array("L9"))
    array[0, 1] = (array[0, 1] + 1) % 3
    assert strength(array) < 2


def test_unknown_array_is_rejected() -> None:
    with pytest.raises(InvalidInput, match="L54"):
        orthogonal_array("L12")
