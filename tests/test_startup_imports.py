"""`studio serve` imports only what its first answer needs: the heavy libraries come with their first use."""

import subprocess
import sys

import pytest

LATER = ("sklearn", "rerun", "scipy", "pinocchio", "numba", "cma")


def _loaded_after(code: str) -> list[str]:
    probe = f"import sys; {code}; print(' '.join(m for m in {LATER!r} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout.split()


def test_the_app_imports_none_of_the_first_use_libraries():
    assert _loaded_after("import studio.api.app, studio.serve, studio.cli") == []


@pytest.mark.parametrize(
    ("code", "library"),
    [
        ("from studio.sim.robot import load_robot; load_robot('hoap3').arm('right')", "pinocchio"),
        (
            "import numpy as np; from studio.learn.gmm import GMM; "
            "X = np.random.default_rng(0).normal(size=(20, 2)); "
            "GMM(1).fit(X).score_samples(X)",
            "scipy",
        ),
    ],
)
def test_a_library_comes_with_its_first_use(code, library):
    assert library in _loaded_after(code)
