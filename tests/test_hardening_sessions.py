"""Hardening of the sessions (issue 12): lazy opening, idle closing, deletion that frees, damaged sessions
that cannot break the listing, poisoned archives refused whole, listings that never wait for a command."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import pytest
from test_hardening_record import os_threads
from test_session import synthetic_demo, toy_rollout, wait_for

from studio.exceptions import Conflict, InvalidInput
from studio.session.manager import SessionManager
from studio.store.folder import Store


def archive(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for name, content in members.items():
            z.writestr(name, content)
    return buffer.getvalue()


@pytest.fixture
def trained(tmp_path: Path) -> tuple[SessionManager, str, dict[str, bytes]]:
    """A manager and a session with two demonstrations, a model and a finished job; its archive members."""
    m = SessionManager(Store(tmp_path / "a"), recording=False, rollout=toy_rollout())
    s = m.create()
    s.upload_demonstration(synthetic_demo(0.1))
    s.upload_demonstration(synthetic_demo(0.2))
    s.train(components=1)
    job = s.start_relearning("cmaes", budget=3, seed=0, stop_on_success=False)
    wait_for(lambda: s.job(job["id"])["status"] != "running")
    with zipfile.ZipFile(io.BytesIO(m.export(s.id))) as z:
        members = {name: z.read(name) for name in z.namelist()}
    return m, s.id, members


def test_start_up_opens_no_session(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=True)
    ids = [m.create().id for _ in range(5)]
    m.close()
    threads = os_threads()
    again = SessionManager(Store(tmp_path), recording=True)
    assert sorted(s["id"] for s in again.list()) == sorted(ids)
    assert again.open_count() == 0 and os_threads() - threads <= 2  # the idle reaper, nothing per session
    again.get(ids[0])
    assert again.open_count() == 1
    again.close()


def test_deleting_sessions_frees_their_threads(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=True)
    m.delete(m.create().id)  # what is built once per process (the blueprint stream)
    threads, fds = os_threads(), len(os.listdir("/proc/self/fd"))
    ids = [m.create().id for _ in range(20)]
    assert os_threads() > threads + 20
    for session_id in ids:
        m.delete(session_id)
    assert abs(os_threads() - threads) <= 2 and m.list() == []
    assert len(os.listdir("/proc/self/fd")) <= fds + 2
    m.close()


def test_idle_sessions_are_closed_and_open_again(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=True, idle_seconds=3600)
    s = m.create()
    s.upload_demonstration(synthetic_demo(0.1))
    before = s.summary()
    assert m.close_idle(0.0) == 1 and m.open_count() == 0
    assert m.list() == [before]
    again = m.get(s.id)
    assert again is not s and again.summary() == before
    unsubscribe = again.subscribe(lambda event: None)  # a browser follows it: kept open
    assert m.close_idle(0.0) == 0
    unsubscribe()
    assert m.close_idle(0.0) == 1
    m.close()


def test_listing_answers_while_a_command_holds_its_lock(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    busy, other = m.create(), m.create()
    busy.upload_demonstration(synthetic_demo(0.1))
    held, release = threading.Event(), threading.Event()

    def long_command() -> None:
        with busy.lock:
            held.set()
            release.wait(30)

    worker = threading.Thread(target=long_command)
    worker.start()
    try:
        assert held.wait(30)
        started = time.monotonic()
        listing = m.list()
        summary = busy.summary()
        elapsed = time.monotonic() - started
        assert elapsed < 1.0
        assert summary["demonstrations"] == [0] and {s["id"] for s in listing} == {busy.id, other.id}
    finally:
        release.set()
        worker.join(30)
    m.close()


def test_a_damaged_session_is_listed_with_its_reason_and_can_be_deleted(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    good, bad = m.create(), m.create()
    m.close()
    meta = json.loads((tmp_path / bad.id / "session.json").read_text())
    (tmp_path / bad.id / "session.json").write_text(json.dumps({**meta, "model": {}}))
    again = SessionManager(Store(tmp_path), recording=False)
    listing = {s["id"]: s for s in again.list()}
    assert listing[good.id].get("damaged") is None
    assert "model" in listing[bad.id]["damaged"]
    with pytest.raises(Conflict, match="damaged"):
        again.get(bad.id)
    again.delete(bad.id)
    assert [s["id"] for s in again.list()] == [good.id] and not (tmp_path / bad.id).exists()


def _poison(members: dict[str, bytes], case: str) -> dict[str, bytes]:
    meta = json.loads(members["session.json"])
    job = meta["jobs"][0]
    changed = dict(members)
    if case == "model {}":
        meta["model"] = {}
    elif case == "job []":
        changed[f"runs/{job}.json"] = b"[]"
    elif case == "job status only":
        changed[f"runs/{job}.json"] = json.dumps({"status": "done"}).encode()
    elif case == "bad reproductions":
        meta["reproductions"] = [{"id": "x"}]
    elif case == "negative counter":
        meta["next_demonstration"] = -1
    elif case == "count is a bool":
        meta["next_reproduction"] = True
    elif case == "unreferenced member":
        changed["demonstrations/7.npz"] = members["demonstrations/0.npz"]
    elif case == "missing member":
        del changed["demonstrations/1.npz"]
    elif case == "bad model file":
        changed["model.json"] = b'{"frames": 3}'
    if "session.json" not in changed or case in (
        "model {}",
        "bad reproductions",
        "negative counter",
        "count is a bool",
    ):
        changed["session.json"] = json.dumps(meta).encode()
    return changed


POISONS = ("model {}", "job []", "job status only", "bad reproductions", "negative counter",
           "count is a bool", "unreferenced member", "missing member", "bad model file")  # fmt: skip


@pytest.mark.parametrize("case", POISONS)
def test_every_poisoned_archive_is_refused_and_keeps_nothing(
    trained: tuple[SessionManager, str, dict[str, bytes]], case: str
) -> None:
    m, sid, members = trained
    before = sorted(p.name for p in m.store.root.iterdir())
    with pytest.raises(InvalidInput):
        m.import_archive(archive(_poison(members, case)))
    assert sorted(p.name for p in m.store.root.iterdir()) == before
    assert [s["id"] for s in m.list()] == [sid]
    assert m.import_archive(archive(members)).summary()["demonstrations"] == [0, 1]


BOMB_SCRIPT = """
import io, sys, zipfile
from studio.exceptions import InvalidInput
from studio.store.folder import Store
buffer = io.BytesIO()
with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("session.json", b"{}")
    with z.open("runs/x.json", "w") as f:
        for _ in range(400):
            f.write(b" " * (1 << 20))
lied = bytearray(buffer.getvalue())
with zipfile.ZipFile(io.BytesIO(bytes(lied))) as z:
    local = z.getinfo("runs/x.json").header_offset
lied[local + 22 : local + 26] = (1000).to_bytes(4, "little")  # declared size, local header
central = bytes(lied).rfind(b"PK\\x01\\x02")
lied[central + 24 : central + 28] = (1000).to_bytes(4, "little")  # and central directory
del buffer
with open("/proc/self/status") as f:
    base = next(int(x.split()[1]) for x in f if x.startswith("VmRSS:"))
try:
    Store(sys.argv[1]).import_archive(bytes(lied))
except InvalidInput as error:
    print("refused:", error)
with open("/proc/self/status") as f:
    peak = next(int(x.split()[1]) for x in f if x.startswith("VmHWM:"))
print("growth_mb", (peak - base) / 1024)
"""


def test_a_zip_bomb_that_lies_about_its_size_costs_no_memory(tmp_path: Path) -> None:
    """400 MB of spaces declared as 1,000 bytes: refused with at most a few MB inflated."""
    out = subprocess.run(
        [sys.executable, "-c", BOMB_SCRIPT, str(tmp_path)], capture_output=True, text=True, timeout=120,
        cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    assert "refused:" in out.stdout, out.stdout + out.stderr
    growth = float(out.stdout.split("growth_mb")[1])
    assert growth < 100.0, out.stdout
    assert not any(p.name.startswith(".import-") for p in tmp_path.iterdir())


def test_too_many_members_are_refused_before_reading(tmp_path: Path) -> None:
    members = {"session.json": b"{}", **{f"runs/m{k}.json": b"{}" for k in range(2001)}}
    started = time.monotonic()
    with pytest.raises(InvalidInput, match="members"):
        Store(tmp_path).import_archive(archive(members))
    assert time.monotonic() - started < 30


def test_an_imported_session_has_its_recording_rebuilt(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path / "a"), recording=True)
    s = m.create()
    s.upload_demonstration(synthetic_demo(0.1))
    s.train(components=1)
    data = m.export(s.id)
    other = SessionManager(Store(tmp_path / "b"), recording=True)
    imported = other.import_archive(data)
    rrd = other.store.path_of(imported.id, "recording.rrd")
    copy = tmp_path / "download.rrd"
    copy.write_bytes(imported.recording_snapshot())
    from test_record import rows_per_entity, verify

    verify(copy)
    rows = rows_per_entity(copy)
    assert any(e.startswith("/world/demonstrations") or "demonstration" in e for e in rows), rows
    assert rrd.is_file()
    m.close()
    other.close()


ACK_THEN_CRASH = """
import os, sys
sys.path.insert(0, {tests!r})
from test_session import synthetic_demo
from studio.session.manager import SessionManager
m = SessionManager({root!r}, recording=True)
s = m.create()
s.upload_demonstration(synthetic_demo(0.1))
print(s.id, flush=True)
os._exit(0)  # a crash right after the acknowledgement
"""


def test_an_acknowledged_demonstration_is_in_the_recording_through_a_crash(tmp_path: Path) -> None:
    from test_record import rows_per_entity, verify

    script = ACK_THEN_CRASH.format(tests=str(Path(__file__).parent), root=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True,
        cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    session_id = out.stdout.strip().splitlines()[-1]
    again = SessionManager(Store(tmp_path), recording=True)
    copy = tmp_path / "download.rrd"
    copy.write_bytes(again.get(session_id).recording_snapshot())
    verify(copy)
    assert any("demonstrations/0" in entity for entity in rows_per_entity(copy)), rows_per_entity(copy)
    again.close()


def test_a_trial_costs_the_same_late_in_a_run(tmp_path: Path) -> None:
    """Trials are appended: the job's state file does not grow with the run, its trials file by one line."""
    m = SessionManager(Store(tmp_path), recording=False, rollout=toy_rollout())
    s = m.create()
    s.upload_demonstration(synthetic_demo(0.1))
    s.train(components=1)
    sizes = {}
    for budget in (3, 40):
        job = s.start_relearning("cmaes", budget=budget, seed=0, stop_on_success=False)
        wait_for(lambda job=job: s.job(job["id"])["status"] != "running")
        trials = len(s.job(job["id"])["trials"])
        state = (tmp_path / s.id / "runs" / f"{job['id']}.json").stat().st_size
        lines = (tmp_path / s.id / "runs" / f"{job['id']}-trials.jsonl").read_text().count("\n")
        assert lines == trials
        sizes[trials] = state
    (few, small), (many, large) = sorted(sizes.items())
    assert many > 3 * few and large < small + 200, sizes
    m.close()
