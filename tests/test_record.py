"""Tests of studio.store.record: the .rrd passes `rerun rrd verify` and holds the expected entities."""

from __future__ import annotations

import logging
import re
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from studio.store.record import Recorder

RERUN = str(Path(sys.executable).parent / "rerun")


@pytest.fixture(scope="module", autouse=True)
def _no_analytics() -> None:
    subprocess.run([RERUN, "analytics", "disable"], capture_output=True, timeout=60, check=False)


def verify(path: Path) -> None:
    result = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr


def rows_per_entity(path: Path) -> dict[str, int]:
    """Entity path -> number of rows, from `rerun rrd print -v` ("Chunk(...) with N rows (...) - /entity")."""
    out = subprocess.run(
        [RERUN, "rrd", "print", "-v", str(path)], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    rows: dict[str, int] = {}
    for n, entity in re.findall(r"with (\d+) rows \([^)]*\) - (\S+)", out):
        rows[entity] = rows.get(entity, 0) + int(n)
    return rows


def log_everything(recorder: Recorder) -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 2.0, 40)
    hand = np.column_stack([0.2 + 0.1 * t, 0.05 * np.sin(t), 0.1 + 0.02 * t])
    q = rng.normal(scale=0.3, size=(40, 4))
    recorder.log_command("choose robot hoap3, arm right, task box")
    recorder.log_scene([
        {"name": "box", "kind": "box", "position": [0.25, 0.0, 0.05], "size": [0.05, 0.05, 0.05]},
        {"name": "wall", "kind": "obstacle", "position": [0.2, 0.1, 0.1], "size": [0.02, 0.1, 0.2]},
    ])  # fmt: skip
    for k in range(2):
        recorder.log_demonstration(k, t, ("pitch", "roll", "yaw", "elbow"), q + k, hand + 0.01 * k)
    a = rng.normal(size=(3, 3, 3))
    recorder.log_gmm("hand", rng.normal(size=(3, 3)), a @ np.swapaxes(a, 1, 2) + 1e-3 * np.eye(3))
    recorder.log_gmr("hand", t, hand, np.tile(1e-4 * np.eye(3), (40, 1, 1)))
    recorder.log_reproduction(
        "gamma-ik", t, hand, q, success=False, cost=1.25, joint_names=["a", "b", "c", "d"]
    )
    for i in range(5):
        recorder.log_trial("job1", i, reward=-1.0 + 0.3 * i, success=i == 4, hand_path=hand + 0.001 * i)


def test_recording_verifies_and_lists_entities(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    recorder = Recorder(path, "0123456789ab")
    log_everything(recorder)
    assert recorder.flush()
    recorder.close()
    recorder.close()  # Idempotent.
    verify(path)
    rows = rows_per_entity(path)
    expected = [
        "/log/commands", "/log/results", "/world/scene/box", "/world/scene/wall",
        "/world/demonstrations/0/hand_path", "/world/demonstrations/1/hand", "/world/gmm/hand",
        "/world/gmr/hand/mean", "/world/gmr/hand/envelope", "/curves/gmr/hand/std",
        "/curves/demonstrations/1/joint_angles", "/world/reproductions/gamma-ik/hand_path",
        "/curves/reproductions/gamma-ik/joint_angles", "/world/relearning/job1/trial",
        "/curves/relearning/job1/reward", "/curves/relearning/job1/best_reward",
    ]  # fmt: skip
    assert [e for e in expected if e not in rows] == []
    assert rows["/curves/relearning/job1/reward"] == 5 and rows["/world/demonstrations/1/hand"] == 40
    assert any(e.startswith("/viewport") for e in rows)  # The default blueprint is in the file.
    assert not (tmp_path / "recording.previous.rrd").exists()


def test_many_threads_lose_nothing(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    with Recorder(path, "0123456789ac") as recorder:

        def work(n: int) -> None:
            for i in range(25):
                recorder.log_command(f"thread {n} command {i}")
                recorder.log_trial(f"job{n}", i, reward=float(i), success=False, hand_path=np.zeros((3, 3)))

        threads = [threading.Thread(target=work, args=(n,)) for n in range(8)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    verify(path)
    rows = rows_per_entity(path)
    assert rows["/log/commands"] == 200
    assert [rows[f"/curves/relearning/job{n}/reward"] for n in range(8)] == [25] * 8


def test_reopening_carries_the_earlier_recording(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    with Recorder(path, "0123456789ad") as recorder:
        recorder.log_command("first run")
        recorder.log_scene([{"name": "box", "kind": "box", "position": [0.2, 0, 0], "size": [0.05] * 3}])
    with Recorder(path, "0123456789ad") as recorder:
        recorder.log_trial("job2", 0, reward=1.0, success=True, hand_path=np.zeros((2, 3)))
    verify(path)
    rows = rows_per_entity(path)
    assert "/world/scene/box" in rows and "/curves/relearning/job2/reward" in rows
    assert rows["/log/commands"] == 1
    assert not (tmp_path / "recording.previous.rrd").exists()


def test_bad_calls_never_reach_the_caller(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    path = tmp_path / "recording.rrd"
    with (
        caplog.at_level(logging.ERROR, logger="studio.store.record"),
        Recorder(path, "0123456789ae") as recorder,
    ):
        recorder.log_scene([{"kind": "box"}])  # No name, no position.
        recorder.log_gmm("hand", np.zeros((2, 3)), np.zeros((5, 2)))  # Wrong shapes.
        recorder.log_demonstration(0, [0.0, 1.0], ["a"], [[0.0]], "not an array")
        recorder.log_command(threading.Lock())  # type: ignore[arg-type]  # Cannot be copied.
        recorder.log_command("still recording")
    assert len([r for r in caplog.records if r.levelno >= logging.ERROR]) == 4
    verify(path)
    assert rows_per_entity(path)["/log/commands"] == 1


@pytest.mark.parametrize("how", ["argument", "environment"])
def test_disabled_recorder_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, how: str) -> None:
    if how == "environment":
        monkeypatch.setenv("RERUN", "off")
    before = threading.active_count()
    recorder = Recorder(tmp_path / "recording.rrd", "0123456789af", enabled=how != "argument")
    assert not recorder.enabled and threading.active_count() == before
    log_everything(recorder)
    assert recorder.flush()
    recorder.close()
    assert list(tmp_path.iterdir()) == []


def test_logging_after_close_is_ignored(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    recorder = Recorder(path, "0123456789b0")
    recorder.log_command("before")
    recorder.close()
    recorder.log_command("after")
    assert recorder.flush()
    verify(path)
    assert rows_per_entity(path)["/log/commands"] == 1


def test_reopening_after_a_crash_repairs_the_file(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    script = (
        "import os, sys, numpy as np; from pathlib import Path; from studio.store.record import Recorder\n"
        "r = Recorder(Path(sys.argv[1]), '0123456789b1')\n"
        "for i in range(10): r.log_trial('job', i, float(i), False, np.zeros((2, 3)))\n"
        "r.flush(); os._exit(0)  # A crash: the file has no footer.\n"
    )
    subprocess.run([sys.executable, "-c", script, str(path)], check=True, timeout=60)
    assert (
        subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, timeout=60).returncode != 0
    )
    with Recorder(path, "0123456789b1") as recorder:
        recorder.log_command("after the crash")
    verify(path)
    assert rows_per_entity(path)["/curves/relearning/job/reward"] == 10


def test_snapshot_is_a_complete_file_and_recording_goes_on(tmp_path: Path) -> None:
    path = tmp_path / "recording.rrd"
    with Recorder(path, "0123456789b2") as recorder:
        recorder.log_command("before the download")
        data = recorder.snapshot()
        assert data is not None
        recorder.log_command("after the download")
    copy = tmp_path / "download.rrd"
    copy.write_bytes(data)
    verify(copy)
    assert rows_per_entity(copy)["/log/commands"] == 1
    verify(path)
    assert rows_per_entity(path)["/log/commands"] == 2
    assert Recorder(tmp_path / "off.rrd", "0123456789b3", enabled=False).snapshot() is None


def _scalars(path: Path, entity: str) -> dict[int, float]:
    """Trial -> value of the Scalars of ``entity``, from `rerun rrd print -vvv`'s chunk tables."""
    out = subprocess.run(
        [RERUN, "rrd", "print", "-vvv", str(path)], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    values: dict[int, float] = {}
    for chunk in out.split("Chunk(")[1:]:
        if chunk.split("\n", 1)[0].endswith(f"- {entity} - "):
            for trial, value in re.findall(r"row_\S+\s+┆ (\d+)\s+┆ \S+\s+┆ \[([^\]]+)\]", chunk):
                values[int(trial)] = float(value)
    return values


def test_trials_queued_together_keep_each_row(tmp_path: Path) -> None:
    """Trials are written in batches of columns (#15): each keeps its index, reward and best reward."""
    path = tmp_path / "recording.rrd"
    rewards = [float((7 * i) % 11) for i in range(60)]
    with Recorder(path, "0123456789af") as recorder:
        for i, reward in enumerate(rewards):
            recorder.log_trial(
                "job", i, reward=reward, success=i % 5 == 0, hand_path=np.full((4, 3), i, float)
            )
            if i == 29:
                recorder.log_command("between the trials")
    verify(path)
    rows = rows_per_entity(path)
    assert rows["/world/relearning/job/trial"] == 60 and rows["/log/results"] == 60
    assert _scalars(path, "/curves/relearning/job/reward") == dict(enumerate(rewards))
    assert _scalars(path, "/curves/relearning/job/best_reward") == dict(
        enumerate(np.maximum.accumulate(rewards))
    )
