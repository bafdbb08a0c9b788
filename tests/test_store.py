"""Tests of studio.store.folder: atomic writes, validation of names, files and archives, round trips."""

from __future__ import annotations

import io
import json
import os
import stat
import threading
import zipfile
from pathlib import Path
from typing import IO

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.exceptions import InvalidInput, NotFound
from studio.store import codec as store_module
from studio.store.folder import SCHEMA_VERSION, Store, atomic_write, check_relpath


@pytest.fixture
def store(tmp_path: Path) -> Store:
    return Store(tmp_path / "sessions")


@pytest.fixture
def session(store: Store) -> str:
    session_id = store.create({"robot": "hoap3", "arm": "right", "task": "box", "scene": {"objects": []}})
    rng = np.random.default_rng(0)
    arrays = {
        "t": np.linspace(0.0, 2.0, 50),
        "joint_angles": rng.normal(size=(50, 4)),
        "gripper": np.zeros(50),
    }
    store.save_array_bundle(session_id, "demonstrations/0.npz", arrays, {"seed": 0, "source": "teacher"})
    store.save_json(session_id, "model.json", {"schema_version": 1, "priors": [0.5, 0.5]})
    store.save_json(session_id, "runs/job1.json", {"status": "done", "rewards": [1.0, 2.0]})
    return session_id


def snapshot(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def zip_bytes(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buffer.getvalue()


def test_create_load_list_delete(store: Store, session: str) -> None:
    meta = store.load_meta(session)
    assert meta["id"] == session and meta["schema_version"] == SCHEMA_VERSION
    assert (meta["robot"], meta["arm"], meta["task"]) == ("hoap3", "right", "box")
    assert store.exists(session) and not store.exists("0" * 12) and not store.exists("../etc")
    other = store.create({"robot": "robota2"})
    assert [m["id"] for m in store.list()] == [session, other]
    assert store.files(session) == ["demonstrations/0.npz", "model.json", "runs/job1.json", "session.json"]
    assert store.files(session, "demonstrations") == ["demonstrations/0.npz"]
    store.delete(other)
    assert not store.exists(other) and [m["id"] for m in store.list()] == [session]
    assert not any(p.name.startswith(".") for p in store.root.iterdir())
    with pytest.raises(NotFound):
        store.load_meta(other)


def test_meta_and_bundle_round_trip(store: Store, session: str) -> None:
    meta = store.load_meta(session)
    store.save_meta(session, {**meta, "settings": {"alphas": [0.2, 0.3, 0.5]}})
    assert store.load_meta(session)["settings"] == {"alphas": [0.2, 0.3, 0.5]}
    arrays, bundle_meta = store.load_array_bundle(session, "demonstrations/0.npz")
    assert bundle_meta == {"seed": 0, "source": "teacher"}
    assert sorted(arrays) == ["gripper", "joint_angles", "t"]
    np.testing.assert_array_equal(arrays["joint_angles"], np.random.default_rng(0).normal(size=(50, 4)))
    store.delete_file(session, "demonstrations/0.npz")
    assert store.files(session, "demonstrations") == []
    with pytest.raises(NotFound):
        store.delete_file(session, "demonstrations/0.npz")


@pytest.mark.parametrize(
    "session_id", ["../x", "", "ABCDEF012345", "0123456789abc", "0123456789a/", 12, None]
)
def test_ids_are_validated(store: Store, session_id: object) -> None:
    with pytest.raises(NotFound):
        store.load_meta(session_id)  # type: ignore[arg-type]
    assert not store.exists(session_id)


@pytest.mark.parametrize(
    "relpath",
    ["../session.json", "/etc/passwd", "demonstrations/../../x.json", "a/b/c.json", ".hidden.json", "x.pkl",
     "model.json/", "demonstrations\\0.npz", "Runs/a.json", "", "model.json\x00", "..", "./model.json"],
)  # fmt: skip
def test_traversal_rejected(store: Store, session: str, relpath: str) -> None:
    before = snapshot(store.root)
    with pytest.raises(InvalidInput):
        store.save_json(session, relpath, {"x": 1})
    with pytest.raises(InvalidInput):
        store.path_of(session, relpath)
    assert snapshot(store.root) == before


def test_symlink_out_of_session_rejected(store: Store, session: str, tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (store.root / session / "evil").symlink_to(outside, target_is_directory=True)
    with pytest.raises(InvalidInput, match="outside the session"):
        store.save_json(session, "evil/x.json", {"x": 1})
    assert list(outside.iterdir()) == []


_TOKENS = [
    "..",
    ".",
    "",
    "a",
    "demonstrations",
    "runs",
    "model.json",
    "0.npz",
    "recording.rrd",
    ".hidden.json",
    "a b.json",
    "x.json\x00",
    "\\",
    "~",
    "%2e%2e",
    "Runs",
    "x.pkl",
    "-x.json",
    "x.json.npz",
    "é.json",
]
_SEGMENT = st.one_of(st.sampled_from(_TOKENS), st.text(alphabet="abcAZ09_-./\\:\x00 ~", max_size=12))


@settings(max_examples=300, deadline=None)
@given(parts=st.lists(_SEGMENT, min_size=1, max_size=4))
def test_relpath_validation_property(parts: list[str]) -> None:
    relpath = "/".join(parts)
    try:
        accepted = check_relpath(relpath)
    except InvalidInput:
        return
    path = Path(accepted)
    assert not path.is_absolute() and ".." not in path.parts and len(path.parts) <= 2
    assert "\\" not in accepted and "\x00" not in accepted and not accepted.startswith(".")
    assert path.suffix in (".json", ".npz", ".rrd") and all(not p.startswith(".") for p in path.parts)
    root = Path("/sessions/0123456789ab")
    assert (root / accepted).resolve().is_relative_to(root)


@given(
    directory=st.one_of(st.none(), st.from_regex(r"[a-z][a-z0-9_-]{0,31}", fullmatch=True)),
    stem=st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}", fullmatch=True),
    suffix=st.sampled_from([".json", ".npz", ".rrd"]),
)
def test_well_formed_relpaths_accepted(directory: str | None, stem: str, suffix: str) -> None:
    relpath = f"{directory}/{stem}{suffix}" if directory else f"{stem}{suffix}"
    assert check_relpath(relpath) == relpath


def test_crash_mid_write_keeps_old_file(store: Store, session: str, monkeypatch: pytest.MonkeyPatch) -> None:
    before = snapshot(store.root)

    def failing_replace(src: str, dst: str) -> None:
        raise OSError("simulated crash before rename")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="simulated"):
        store.save_json(session, "model.json", {"priors": [1.0]})
    monkeypatch.undo()

    def write_half(f: IO[bytes]) -> None:
        f.write(b'{"priors": [0.')
        raise RuntimeError("simulated crash mid-write")

    with pytest.raises(RuntimeError, match="simulated"):
        atomic_write(store.root / session / "model.json", write_half)
    assert snapshot(store.root) == before  # Old content intact and no temporary file left behind.


@pytest.mark.parametrize("value", [float("nan"), float("inf"), object()])
def test_unwritable_json_writes_nothing(store: Store, session: str, value: object) -> None:
    before = snapshot(store.root)
    with pytest.raises(InvalidInput, match="model.json"):
        store.save_json(session, "model.json", {"x": value})
    assert snapshot(store.root) == before


def test_bad_arrays_refused(store: Store, session: str) -> None:
    before = snapshot(store.root)
    for arrays in ({"t": np.array([0.0, np.nan])}, {"t": np.array([object()])}, {"../t": np.zeros(2)}):
        with pytest.raises(InvalidInput):
            store.save_array_bundle(session, "demonstrations/1.npz", arrays, {})
    with pytest.raises(InvalidInput, match="bytes, at most 2048"):
        Store(store.root, max_file_bytes=2048).save_json(session, "model.json", {"x": [0.5] * 1000})
    with pytest.raises(InvalidInput, match="at most 10"):
        Store(store.root, max_array_elements=10).save_array_bundle(session, "demonstrations/1.npz",
                                                                   {"t": np.zeros(11)}, {})  # fmt: skip
    assert snapshot(store.root) == before


def test_corrupted_files_give_clear_errors(store: Store, session: str) -> None:
    directory = store.root / session
    (directory / "model.json").write_bytes(b'{"priors": [0.5,')
    (directory / "demonstrations" / "0.npz").write_bytes(b"PK\x03\x04 truncated")
    (directory / "runs" / "job1.json").write_bytes(b'{"reward": NaN}')
    before = snapshot(store.root)
    with pytest.raises(InvalidInput, match=f"{session}/model.json"):
        store.load_json(session, "model.json")
    with pytest.raises(InvalidInput, match="demonstrations/0.npz"):
        store.load_array_bundle(session, "demonstrations/0.npz")
    with pytest.raises(InvalidInput, match="runs/job1.json"):
        store.load_json(session, "runs/job1.json")
    assert snapshot(store.root) == before


def test_schema_versions(store: Store, session: str) -> None:
    path = store.root / session / "session.json"
    meta = json.loads(path.read_text())
    path.write_text(json.dumps({**meta, "schema_version": SCHEMA_VERSION + 1}))
    with pytest.raises(InvalidInput, match="newer studio"):
        store.load_meta(session)
    assert store.list() == []  # An unreadable session is skipped, not fatal.
    path.write_text(json.dumps({**meta, "schema_version": "1"}))
    with pytest.raises(InvalidInput, match="schema_version"):
        store.load_meta(session)


def test_migration_hook(store: Store, session: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(store_module, "SCHEMA_VERSION", 2)
    monkeypatch.setitem(
        store_module.MIGRATIONS, 1, lambda m: {**m, "scene": {"objects": [], "migrated": True}}
    )
    meta = store.load_meta(session)
    assert meta["schema_version"] == 2 and meta["scene"]["migrated"] is True


def test_export_import_round_trip(store: Store, session: str, tmp_path: Path) -> None:
    (store.root / session / "recording.rrd").write_bytes(b"not carried")
    archive = store.export(session)
    other = Store(tmp_path / "elsewhere")
    new_id = other.import_archive(archive)
    assert new_id != session
    assert other.files(new_id) == ["demonstrations/0.npz", "model.json", "runs/job1.json", "session.json"]
    old_meta, new_meta = store.load_meta(session), other.load_meta(new_id)
    assert new_meta["id"] == new_id and new_meta["imported_from"] == session
    for key in ("robot", "arm", "task", "scene", "created", "schema_version"):
        assert new_meta[key] == old_meta[key]
    assert other.load_json(new_id, "runs/job1.json") == store.load_json(session, "runs/job1.json")
    (a, ma), (b, mb) = (
        s.load_array_bundle(i, "demonstrations/0.npz") for s, i in ((store, session), (other, new_id))
    )
    assert ma == mb and a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def _good_members(store: Store, session: str) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(store.export(session))) as z:
        return {name: z.read(name) for name in z.namelist()}


def _bad_archives(store: Store, session: str) -> dict[str, bytes]:
    good = _good_members(store, session)
    meta = json.loads(good["session.json"])
    nan_npz = io.BytesIO()
    np.savez(nan_npz, t=np.array([0.0, np.inf]), __meta__=np.array("{}"))
    pickled = io.BytesIO()
    np.savez(pickled, t=np.array([{"a": 1}], dtype=object), __meta__=np.array("{}"))
    link = io.BytesIO()
    with zipfile.ZipFile(link, "w") as z:
        for name, data in good.items():
            z.writestr(name, data)
        info = zipfile.ZipInfo("model2.json")
        info.external_attr = (stat.S_IFLNK | 0o777) << 16
        z.writestr(info, "/etc/passwd")
    return {
        "not a zip": b"hello",
        "traversal": zip_bytes({**good, "../evil.json": b"{}"}),
        "absolute": zip_bytes({**good, "/tmp/evil.json": b"{}"}),
        "nested": zip_bytes({**good, "demonstrations/../../evil.json": b"{}"}),
        "pickle suffix": zip_bytes({**good, "x.pkl": b"x"}),
        "recording": zip_bytes({**good, "recording.rrd": b"x"}),
        "no session": zip_bytes({k: v for k, v in good.items() if k != "session.json"}),
        "bad json": zip_bytes({**good, "model.json": b"{oops"}),
        "nan json": zip_bytes({**good, "model.json": b'{"a": NaN}'}),
        "future": zip_bytes({**good, "session.json": json.dumps({**meta, "schema_version": 99}).encode()}),
        "nan array": zip_bytes({**good, "demonstrations/1.npz": nan_npz.getvalue()}),
        "pickled array": zip_bytes({**good, "demonstrations/1.npz": pickled.getvalue()}),
        "broken npz": zip_bytes({**good, "demonstrations/1.npz": b"PK\x03\x04 broken"}),
        "symlink": link.getvalue(),
        "too big": zip_bytes({**good, "big.json": b" " * 5000 + b"{}"}),
    }


@pytest.mark.parametrize(
    "case",
    ["not a zip", "traversal", "absolute", "nested", "pickle suffix", "recording", "no session", "bad json",
     "nan json", "future", "nan array", "pickled array", "broken npz", "symlink", "too big"],
)  # fmt: skip
def test_malformed_archive_writes_nothing(store: Store, session: str, case: str) -> None:
    archive = _bad_archives(store, session)[case]
    small = Store(store.root, max_file_bytes=4096)
    before = snapshot(store.root)
    with pytest.raises(InvalidInput):
        small.import_archive(archive)
    assert snapshot(store.root) == before
    assert not any(p.name.startswith(".") for p in store.root.iterdir())


def test_import_failure_while_writing_leaves_nothing(
    store: Store, session: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    archive = store.export(session)
    before = snapshot(store.root)

    def failing_rename(src: str, dst: str) -> None:
        raise OSError("simulated crash")

    monkeypatch.setattr(os, "rename", failing_rename)
    with pytest.raises(OSError):
        store.import_archive(archive)
    assert snapshot(store.root) == before and len(list(store.root.iterdir())) == 1


def test_plain_npz_in_archive_accepted(store: Store, session: str) -> None:
    plain = io.BytesIO()
    np.savez(plain, joint_angles=np.zeros((5, 4)), joint_names=np.array(["a", "b", "c", "d"]))
    archive = zip_bytes({**_good_members(store, session), "demonstrations/1.npz": plain.getvalue()})
    new_id = store.import_archive(archive)
    arrays, meta = store.parse_array_bundle(
        store.path_of(new_id, "demonstrations/1.npz").read_bytes(), "plain", require_meta=False
    )
    assert meta == {} and arrays["joint_names"].tolist() == ["a", "b", "c", "d"]


def test_concurrent_writers_leave_one_whole_file(store: Store, session: str) -> None:
    def write(n: int) -> None:
        for i in range(20):
            store.save_json(session, "model.json", {"writer": n, "i": i, "payload": [float(n)] * 500})

    threads = [threading.Thread(target=write, args=(n,)) for n in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    model = store.load_json(session, "model.json")
    assert model["i"] == 19 and model["payload"] == [float(model["writer"])] * 500
    assert not any(p.name.startswith(".tmp-") for p in (store.root / session).iterdir())
