"""Hardening of studio.store.record: no native thread or memory outlives a snapshot or a closed recorder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from studio.store.record import Recorder

RERUN = str(Path(sys.executable).parent / "rerun")


@pytest.fixture(scope="module", autouse=True)
def _no_analytics() -> None:
    subprocess.run([RERUN, "analytics", "disable"], capture_output=True, timeout=60, check=False)


def os_threads() -> int:
    """Threads of this process as the kernel counts them (Rerun's native threads included)."""
    return len(os.listdir("/proc/self/task"))


def rss_mb() -> float:
    """Resident memory of this process [MB], from /proc/self/status."""
    with open("/proc/self/status") as f:
        line = next(x for x in f if x.startswith("VmRSS:"))
    return int(line.split()[1]) / 1024


def test_100_snapshots_leave_no_thread_and_little_memory(tmp_path: Path) -> None:
    with Recorder(tmp_path / "recording.rrd", "0123456789c0") as recorder:
        recorder.log_trial("job", 0, 1.0, False, np.zeros((20, 3)))
        assert recorder.snapshot() is not None  # the first one builds what is built once per process
        threads, rss = os_threads(), rss_mb()
        for k in range(100):
            recorder.log_command(f"command {k}")
            assert recorder.snapshot() is not None
        assert abs(os_threads() - threads) <= 2
        assert rss_mb() - rss < 50.0
    copy = tmp_path / "download.rrd"
    copy.write_bytes(recorder.snapshot() or b"")
    assert not copy.stat().st_size  # closed: no snapshot


def test_closed_recorders_free_their_threads(tmp_path: Path) -> None:
    with Recorder(tmp_path / "warm.rrd", "0123456789c1") as recorder:
        recorder.log_command("warm up")
    threads = os_threads()
    for k in range(30):
        with Recorder(tmp_path / f"{k}.rrd", f"0123456789{k:02x}") as recorder:
            recorder.log_command("one")
    assert abs(os_threads() - threads) <= 2


def test_every_file_keeps_the_default_blueprint(tmp_path: Path) -> None:
    """The blueprint built once is written into every recording, not only the first."""
    for k in range(3):
        with Recorder(tmp_path / f"{k}.rrd", f"0123456789d{k}") as recorder:
            recorder.log_command("one")
    out = subprocess.run(
        [RERUN, "rrd", "print", str(tmp_path / "2.rrd")], capture_output=True, text=True, timeout=60
    ).stdout
    assert "Blueprint" in out


def test_neither_snapshots_nor_reopening_make_the_file_grow(tmp_path: Path) -> None:
    """A download copies the file apart, and a reopened file keeps one blueprint: the recording on disk
    is as large after 20 downloads and 3 reopenings as without them."""
    sizes = []
    for name, snapshots, reopenings in (("plain", 0, 0), ("used", 20, 3)):
        path = tmp_path / f"{name}.rrd"
        for _ in range(reopenings + 1):
            with Recorder(path, "0123456789e0") as recorder:
                for _ in range(snapshots):
                    assert recorder.snapshot() is not None
        with Recorder(path, "0123456789e0") as recorder:
            recorder.log_command("last")
        sizes.append(path.stat().st_size)
    assert sizes[1] < 1.2 * sizes[0], sizes


CONCURRENT_SNAPSHOTS = """
import os, sys, tempfile, threading
from pathlib import Path
import numpy as np
from studio.store.record import Recorder
root, stuck = Path(tempfile.mkdtemp()), []
def learner(k):
    for round_ in range(6):
        with Recorder(root / f"{k}-{round_}.rrd", f"{k:06d}{round_:06d}") as recorder:
            for j in range(3):
                t, mean, covariance = np.linspace(0, 1, 50), np.zeros((50, 3)), np.tile(np.eye(3), (50, 1, 1))
                recorder.log_gmr("hand", t, mean, covariance)
                recorder.log_command(f"command {j}")
                if recorder.snapshot(timeout=60) is None:
                    stuck.append(k)
threads = [threading.Thread(target=learner, args=(k,), daemon=True) for k in range(8)]
for thread in threads:
    thread.start()
for thread in threads:
    thread.join(120)
print(sum(t.is_alive() for t in threads), len(stuck), flush=True)
os._exit(0)
"""


def test_concurrent_snapshots_of_many_sessions_do_not_deadlock() -> None:
    """8 sessions recording, downloading and closing at once (the classroom soak hung on this: Rerun 0.41's
    sweep of orphaned streams deadlocked against a stream being created or dropped in another thread)."""
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root)}
    try:
        run = subprocess.run(
            [sys.executable, "-c", CONCURRENT_SNAPSHOTS], capture_output=True, text=True, env=env, timeout=240
        )
    except subprocess.TimeoutExpired:
        pytest.fail("the recorders deadlocked: no answer within 240 s (without the fix: hung every run)")
    assert run.stdout.split() == ["0", "0"], run.stderr[-2000:]  # no thread left, no snapshot timed out
