"""DTW temporal alignment of demonstrations."""

import numpy as np
import pytest

from studio.exceptions import DemonstrationError, InvalidInput
from studio.learn.align import align_demonstrations, dtw_distance, dtw_path


def naive_dtw(a: np.ndarray, b: np.ndarray) -> float:
    D = np.full((len(a) + 1, len(b) + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            D[i, j] = np.linalg.norm(a[i - 1] - b[j - 1]) + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    return D[-1, -1]


def curve(s: np.ndarray) -> np.ndarray:
    return np.column_stack([np.sin(2 * np.pi * s), s**2, np.cos(np.pi * s)])


def test_dtw_matches_the_textbook_recursion() -> None:
    rng = np.random.default_rng(0)
    for n, m in [(1 + 1, 2), (7, 13), (20, 9)]:
        a, b = rng.normal(size=(n, 2)), rng.normal(size=(m, 2))
        assert dtw_distance(a, b) == pytest.approx(naive_dtw(a, b), rel=1e-12)
        assert dtw_distance(a, b) == pytest.approx(dtw_distance(b, a), rel=1e-12)
    assert dtw_distance(rng.normal(size=5), rng.normal(size=8)) >= 0


def test_a_time_warped_copy_aligns_back() -> None:
    s = np.linspace(0, 1, 400)
    reference, warped = curve(s), curve(s**1.4)
    distance, path = dtw_path(reference, warped)
    euclidean = np.linalg.norm(reference - warped, axis=1).sum()
    assert distance < 0.02 * euclidean
    assert distance == pytest.approx(dtw_distance(reference, warped))
    steps = np.diff(path, axis=0)
    assert np.all(steps >= 0) and np.all(steps <= 1) and np.all(steps.sum(axis=1) >= 1)
    np.testing.assert_array_equal(path[0], [0, 0])
    np.testing.assert_array_equal(path[-1], [399, 399])
    assert dtw_distance(reference, reference) == 0.0


def test_align_demonstrations_recovers_the_reference() -> None:
    s = np.linspace(0, 1, 200)
    demos = [curve(s), curve(s**1.3), curve(s**0.8), curve(s)]
    alignment = align_demonstrations(demos, n_samples=100)
    assert alignment.reference in (0, 3)  # Medoid: an unwarped copy.
    assert alignment.trajectories.shape == (4, 100, 3)
    np.testing.assert_allclose(alignment.t, np.linspace(0, 199, 100))
    target = curve(np.linspace(0, 1, 100))
    for aligned in alignment.trajectories:
        assert np.abs(aligned - target).max() < 0.06
    assert alignment.distances[alignment.reference] == 0.0
    assert np.all(np.isfinite(alignment.trajectories))


def test_pairs_give_the_reference_time_base() -> None:
    t1, t2 = np.linspace(0, 2.0, 150), np.linspace(0, 3.0, 220)
    alignment = align_demonstrations([(t1, curve(t1 / 2.0)), (t2, curve((t2 / 3.0) ** 1.2))], reference=0)
    np.testing.assert_allclose(alignment.t, t1)
    np.testing.assert_allclose(alignment.trajectories[1], curve(t1 / 2.0), atol=0.05)


def test_bad_input() -> None:
    with pytest.raises(InvalidInput, match="finite"):
        dtw_distance(np.array([0.0, np.nan]), np.zeros(3))
    with pytest.raises(InvalidInput, match="same dimension"):
        dtw_distance(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(InvalidInput, match="T >= 2"):
        dtw_distance(np.zeros((1, 2)), np.zeros((3, 2)))
    with pytest.raises(DemonstrationError, match="at least 1"):
        align_demonstrations([])
    with pytest.raises(DemonstrationError, match="strictly increasing"):
        align_demonstrations([(np.zeros(5), np.zeros((5, 2)))])
    with pytest.raises(DemonstrationError, match="same dimension"):
        align_demonstrations([np.zeros((5, 2)), np.zeros((5, 3))])
    with pytest.raises(InvalidInput, match="reference"):
        align_demonstrations([np.zeros((5, 2))], reference=2)


def reference_dtw_path(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """The numpy DTW the compiled one replaced: anti-diagonal fill, backtrack with Python's ``min`` (ties to
    the diagonal, then (i - 1, j))."""
    C = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    n, m = C.shape
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for s in range(2, n + m + 1):
        i = np.arange(max(1, s - m), min(n, s - 1) + 1)
        j = s - i
        D[i, j] = C[i - 1, j - 1] + np.minimum(np.minimum(D[i - 1, j], D[i, j - 1]), D[i - 1, j - 1])
    i, j = n, m
    path = [(i - 1, j - 1)]
    while i > 1 or j > 1:
        i, j = min(((i - 1, j - 1), (i - 1, j), (i, j - 1)), key=lambda ij: D[ij])
        path.append((i - 1, j - 1))
    return float(D[-1, -1]), np.array(path[::-1])


@pytest.mark.parametrize(("n", "m", "d"), [(2, 2, 1), (9, 31, 2), (150, 120, 3), (300, 300, 2)])
def test_the_compiled_dtw_equals_the_numpy_one(n: int, m: int, d: int) -> None:
    rng = np.random.default_rng(n + m)
    a, b = np.cumsum(rng.normal(size=(n, d)), axis=0), np.cumsum(rng.normal(size=(m, d)), axis=0)
    distance, path = dtw_path(a, b)
    expected, expected_path = reference_dtw_path(a, b)
    assert distance == pytest.approx(expected, rel=1e-12)
    assert dtw_distance(a, b) == distance
    np.testing.assert_array_equal(path, expected_path)


def test_ties_go_to_the_diagonal_as_before() -> None:
    a = np.zeros((6, 1))  # every cost is 0: every step ties
    b = np.zeros((4, 1))
    distance, path = dtw_path(a, b)
    np.testing.assert_array_equal(path, reference_dtw_path(a, b)[1])
    assert distance == 0.0
