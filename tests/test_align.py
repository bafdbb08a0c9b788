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
