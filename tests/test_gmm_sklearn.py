"""The GMM as a scikit-learn estimator (its checks, clone, get_params) and as a JSON file (save, load)."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.utils.estimator_checks import check_estimator

from studio.exceptions import InvalidInput, NotFittedError
from studio.learn.gmm import GMM

ROOT = Path(__file__).resolve().parents[1]
EXPECTED_FAILURES: dict[str, str] = {}
"""Checks of ``check_estimator`` that GMM is allowed to fail, each with the reason: none today. (The array
API check skips itself unless SCIPY_ARRAY_API is set.)"""


def samples(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.tile(np.linspace(0.0, 1.0, 50), 4)
    return np.column_stack([t, np.sin(np.pi * t) + rng.normal(0, 0.05, t.size)])


@pytest.mark.parametrize("model", [GMM(2, time_column=None), GMM()], ids=["K=2, no time", "default"])
def test_scikit_learn_s_estimator_checks_pass(model: GMM) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "does not inherit from BaseEstimator", convergence on noise
        results = check_estimator(model, expected_failed_checks=EXPECTED_FAILURES, on_fail=None)
    failed = {r["check_name"]: repr(r["exception"]) for r in results if r["status"] == "failed"}
    assert not failed, failed
    assert sum(r["status"] == "passed" for r in results) >= 35


def test_parameters_clone_and_fitted_attributes() -> None:
    model = GMM(3, reg_covar=1e-4)
    assert model.get_params()["n_components"] == 3 and model.get_params()["reg_covar"] == 1e-4
    assert repr(model) == "GMM(n_components=3, reg_covar=0.0001)"
    copy = clone(model)
    assert copy is not model and copy.get_params() == model.get_params()
    with pytest.raises(InvalidInput, match="'n_states' is not a parameter of GMM"):
        model.set_params(n_states=3)
    with pytest.raises(NotFittedError, match="not fitted"):
        model.score(samples())
    X = samples()
    assert model.fit(X, np.zeros(len(X))) is model  # y is accepted and ignored
    assert model.n_features_in_ == 2 and model.score(X) == pytest.approx(model.score_samples(X).mean())
    with pytest.raises(InvalidInput, match="X has 3 features, but GMM is expecting 2"):
        model.score(np.ones((4, 3)))


def test_save_and_load_give_the_same_model(tmp_path: Path) -> None:
    model = GMM("auto", max_components=4).fit(samples())
    path = model.save(tmp_path / "gmm.json")
    text = path.read_text()
    assert json.loads(text)["type"] == "GMM" and b"\x80" not in path.read_bytes()  # JSON, no pickle
    loaded = GMM.load(path)
    X = samples(seed=1)
    np.testing.assert_array_equal(loaded.score_samples(X), model.score_samples(X))
    assert loaded.get_params() == model.get_params() and loaded.bic_ == model.bic_
    assert loaded.n_features_in_ == 2
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(InvalidInput, match="not a saved GMM"):
        GMM.load(tmp_path / "bad.json")
    with pytest.raises(InvalidInput, match="not a saved GMM"):
        GMM.load(tmp_path / "missing.json")


def test_importing_the_gmm_leaves_scikit_learn_out() -> None:
    code = "import sys, studio.learn.gmm, studio.learn.gmr; print('sklearn' in sys.modules)"
    answer = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert answer.stdout.strip() == "False", answer.stderr
