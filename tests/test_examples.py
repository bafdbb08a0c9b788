"""The examples/ scripts run from start to end, each in a fresh folder, and say what they should."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = {
    "lay_learner.py": ["reaches the box: True", "with the wall: fails", "after practising: it gets around"],
    "educator.py": ["alpha=(0.1, 0.1, 0.8)", "nac ", "taguchi ", "cmaes ", "HOAP-2 imitating", "archive:"],
    "headless_test.py": ["headless check passed"],
}


def test_every_example_is_run_here() -> None:
    assert sorted(p.name for p in (ROOT / "examples").glob("*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs(name: str, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "STUDIO_SESSIONS": str(tmp_path / "sessions")}
    env["RERUN"] = "off"
    run = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    for line in EXPECTED[name]:
        assert line in run.stdout, (line, run.stdout[-2000:])
    if name != "headless_test.py":
        assert any((tmp_path / "sessions").iterdir()), "the session was not stored in $STUDIO_SESSIONS"
