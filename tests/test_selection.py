"""Model selection that selects (issue 14): BIC on the effective sample count n / tau of autocorrelated
demonstrations."""

import subprocess
import sys

import numpy as np
import pytest

from studio.learn.em import best_of_em
from studio.learn.gmm import GMM
from studio.learn.selection import autocorrelation_time, bic_scores, subsample_demonstrations
from studio.tasks import box


def _em(Z: np.ndarray, K: int):
    return best_of_em(Z, K, n_init=2, reg_covar=1e-3, max_iter=100, tol=1e-3, time_column=0, random_state=0)


def test_white_steps_have_an_autocorrelation_time_near_one() -> None:
    rng = np.random.default_rng(0)
    walk = np.cumsum(rng.normal(size=(4000, 2)), axis=0)  # independent steps
    Z = np.column_stack([np.tile(np.arange(1000.0), 4), walk])
    groups = np.repeat(np.arange(4), 1000)
    assert autocorrelation_time(Z, groups) < 1.2


def test_the_effective_sample_count_does_not_depend_on_the_sampling_density() -> None:
    t = np.linspace(0.0, 1.0, 600)
    rng = np.random.default_rng(1)
    demos = [
        np.column_stack([t, np.sin(3 * t + rng.normal(0, 0.2)), t**2 + rng.normal(0, 0.05)]) for _ in range(6)
    ]
    Z, groups = np.concatenate(demos), np.repeat(np.arange(6), len(t))
    counts = []
    for per_demo in (30, 60):
        keep = subsample_demonstrations(groups, per_demo)
        counts.append(len(keep) / autocorrelation_time(Z[keep], groups[keep]))
    assert counts[0] == pytest.approx(counts[1], rel=0.25)


@pytest.fixture(scope="module", params=[1, 2])
def box_frames(request):
    demos = box.demonstrate("hoap3", "right", 8, request.param)
    return [
        [(d.t, d.joint_angles) for d in demos],
        [(d.t, d.hand_path) for d in demos],
        [(d.t, d.hand_path - d.objects["box"]) for d in demos],
    ]


def test_k_chosen_on_8_box_demonstrations_lies_in_2_to_8(box_frames) -> None:
    chosen = [
        GMM("auto", random_state=0).fit_demonstrations(None, frame).n_components_ for frame in box_frames
    ]
    assert all(2 <= k <= 8 for k in chosen), chosen


def test_the_plain_bic_picks_the_cap_on_the_same_data(box_frames) -> None:
    frame = box_frames[1]
    Z = np.concatenate([np.column_stack([t, x]) for t, x in frame])
    Z = (Z - Z.mean(axis=0)) / Z.std(axis=0)
    groups = np.concatenate([np.full(len(t), i) for i, (t, _) in enumerate(frame)])
    keep = subsample_demonstrations(groups, 30)
    plain = bic_scores(_em, Z[keep], 10, 0.0)
    corrected = bic_scores(_em, Z[keep], 10, 0.0, groups[keep])
    assert min(plain, key=plain.get) >= 8 > min(corrected, key=corrected.get)


def test_the_scan_runs_the_other_starts_only_near_the_lowest_bic_and_chooses_as_all_starts(
    box_frames, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 15: the BIC scan fits the time-binned start at every K and the k-means++ starts only for the K
    within REFINE_MARGIN states' penalty of the lowest BIC; each of those K keeps the BIC of all starts."""
    from sklearn.mixture import GaussianMixture

    fits = []
    fit = GaussianMixture.fit
    monkeypatch.setattr(GaussianMixture, "fit", lambda self, X, y=None: fits.append(len(X)) or fit(self, X))
    for frame in box_frames:
        gmm = GMM("auto", random_state=0).fit_demonstrations(None, frame)
        X = np.concatenate([np.column_stack([t, x]) for t, x in frame])
        scale = X.std(axis=0)
        Z = (X - X.mean(axis=0)) / scale
        groups = np.concatenate([np.full(len(t), i) for i, (t, _) in enumerate(frame)])
        keep = subsample_demonstrations(groups, 30)
        fits.clear()
        every = bic_scores(_em3, Z[keep], 10, float(np.log(scale).sum()), groups[keep])
        assert len(fits) == 3 * len(every)
        assert gmm.n_components_ == min(every, key=every.get)
        assert gmm.bic_[gmm.n_components_] == every[gmm.n_components_]
        assert all(gmm.bic_[K] >= every[K] for K in every)
        fits.clear()
        GMM("auto", random_state=0).fit_demonstrations(None, frame)
        scan = len(fits) - 3  # less the chosen K's final fit on all samples (3 starts)
        assert len(every) < scan < 3 * len(every)


def _em3(Z: np.ndarray, K: int):
    return best_of_em(Z, K, n_init=3, reg_covar=1e-3, max_iter=100, tol=1e-3, time_column=0, random_state=0)


def test_importing_the_learning_modules_does_not_import_scikit_learn() -> None:
    code = "import sys, studio.learn.em, studio.learn.selection; print('sklearn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
