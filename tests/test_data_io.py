"""Data in and out (issue 13, point 8): demonstrations as CSV, a ``studio teach`` folder imported into a
session (CLI and API), and the trained model's parameters on request."""

from __future__ import annotations

import io
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from test_api import Api, new_session, ok

from studio.cli import main
from studio.demos.demonstration import Demonstration
from studio.demos.files import demonstration_from_csv, demonstration_to_csv
from studio.demos.folder import demonstrations_from_zip, load_demonstration_folder
from studio.exceptions import DemonstrationError
from studio.session.manager import SessionManager
from studio.store.folder import Store
from studio.tasks import get_task

ARRAYS = ("t", "joint_angles", "joint_velocities", "hand_path", "gripper")


@pytest.fixture(scope="module")
def teacher_demo() -> Demonstration:
    return get_task("box").demonstrate("hoap3", "right", 1, 1)[0]


@pytest.fixture
def api(tmp_path: Path) -> Iterator[Api]:
    client = Api(tmp_path)
    yield client
    client.close()


def assert_same(a: Demonstration, b: Demonstration) -> None:
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.objects.keys() == b.objects.keys()
    assert all(np.array_equal(a.objects[k], b.objects[k]) for k in a.objects)
    assert (a.robot, a.arm, a.joint_names, dict(a.meta)) == (b.robot, b.arm, b.joint_names, dict(b.meta))


def test_csv_round_trip_equals_the_original(teacher_demo: Demonstration) -> None:
    text = demonstration_to_csv(teacher_demo)
    lines = text.splitlines()
    assert len(lines) == 2 + len(teacher_demo.t)
    assert lines[1].split(",")[:2] == ["t", f"joint_angles.{teacher_demo.joint_names[0]}"]
    assert_same(demonstration_from_csv(text), teacher_demo)


@pytest.mark.parametrize(
    "damage",
    [
        lambda lines: lines[1:],  # no description line
        lambda lines: [lines[0], lines[1].replace("gripper", "grip"), *lines[2:]],
        lambda lines: [*lines[:5], lines[5] + ",1.0", *lines[6:]],
        lambda lines: [*lines[:5], lines[5].replace(",", ",x", 1), *lines[6:]],
        lambda lines: lines[:8],  # too short a demonstration
    ],
)
def test_damaged_csv_is_refused_naming_the_field(teacher_demo: Demonstration, damage) -> None:
    lines = demonstration_to_csv(teacher_demo).splitlines()
    with pytest.raises(DemonstrationError) as error:
        demonstration_from_csv("\n".join(damage(lines)))
    assert error.value.field in ("csv", "t")


def test_csv_export_and_upload_through_the_api(api: Api, tmp_path: Path) -> None:
    sid = new_session(api, task="box")
    ok(api("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 1, "seed": 2}), 201)
    csv = api("GET", f"/api/sessions/{sid}/demonstrations/0.csv")
    assert csv.status_code == 200 and csv.headers["content-type"].startswith("text/csv")
    added = ok(
        api(
            "POST",
            f"/api/sessions/{sid}/demonstrations/csv?keep=true",
            content=csv.content,
            headers={"content-type": "text/csv"},
        ),
        201,
    )
    assert added["index"] == 1 and added["source"] == "teacher" and added["check"]["keep"] is True
    first, second = (ok(api("GET", f"/api/sessions/{sid}/demonstrations/{k}")) for k in (0, 1))
    for key in ("t", "joint_angles", "hand_path", "gripper", "objects", "joint_names"):
        assert first[key] == second[key], key
    assert api("GET", f"/api/sessions/{sid}/demonstrations/1.csv").content == csv.content
    assert api("GET", f"/api/sessions/{sid}/demonstrations/7.csv").status_code == 404
    other = new_session(api, arm="left")
    refused = api(
        "POST",
        f"/api/sessions/{other}/demonstrations/csv",
        content=csv.content,
        headers={"content-type": "text/csv"},
    )
    assert refused.status_code == 422 and refused.json()["field"] == "robot"
    bad = api(
        "POST",
        f"/api/sessions/{sid}/demonstrations/csv",
        content=b"t,q\n0,1\n",
        headers={"content-type": "text/csv"},
    )
    assert bad.status_code == 422 and bad.json()["field"] == "csv"
    assert len(ok(api("GET", f"/api/sessions/{sid}/demonstrations"))) == 2


def _teach(folder: Path, count: int = 2) -> list[Demonstration]:
    assert main(["teach", "box", "--demos", str(count), "--seed", "4", "--out", str(folder)]) == 0
    return load_demonstration_folder(folder)


def test_teach_folder_imported_through_the_api(api: Api, tmp_path: Path) -> None:
    demos = _teach(tmp_path / "demos")
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for path in sorted((tmp_path / "demos").iterdir()):
            archive.write(path, f"demos/{path.name}")
    assert [d.meta for d in demonstrations_from_zip(buffer.getvalue())] == [d.meta for d in demos]
    sid = new_session(api, task="box")
    added = ok(
        api(
            "POST",
            f"/api/sessions/{sid}/demonstrations/import",
            content=buffer.getvalue(),
            headers={"content-type": "application/zip"},
        ),
        201,
    )
    assert [a["index"] for a in added] == [0, 1] and all(a["source"] == "teacher" for a in added)
    for k, demo in enumerate(demos):
        view = ok(api("GET", f"/api/sessions/{sid}/demonstrations/{k}"))
        assert np.array_equal(view["joint_angles"], demo.joint_angles)
    refused = api(
        "POST",
        f"/api/sessions/{sid}/demonstrations/import",
        content=b"not a zip",
        headers={"content-type": "application/zip"},
    )
    assert refused.status_code == 422 and refused.json()["field"] == "archive"
    assert len(ok(api("GET", f"/api/sessions/{sid}/demonstrations"))) == 2


def test_import_demos_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demos = _teach(tmp_path / "demos", count=3)
    root = tmp_path / "sessions"
    manager = SessionManager(Store(root), recording=False)
    sid = manager.create("hoap3", "right", task="box").id
    manager.close()
    command = ["import-demos", str(tmp_path / "demos"), "--session", sid, "--sessions", str(root)]
    assert main(command) == 0
    assert f"imported 3 demonstrations into session {sid}" in capsys.readouterr().out
    manager = SessionManager(Store(root), recording=False)
    try:  # on disk: a new manager reads them back
        stored = manager.get(sid).demonstrations
        assert sorted(stored) == [0, 1, 2]
        for k, demo in enumerate(demos):
            assert_same(stored[k], demo)
    finally:
        manager.close()
    assert main(["import-demos", str(tmp_path / "none"), "--session", sid, "--sessions", str(root)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_model_parameters_on_request(api: Api) -> None:
    sid = new_session(api, task="box")
    demos = ok(api("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 3, "seed": 1}), 201)
    longest = max(d["duration"] for d in demos)
    info = ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 3}), 201)
    plain = ok(api("GET", f"/api/sessions/{sid}/model"))
    assert plain["parameters"] is None and plain["components"] == info["components"]
    full = ok(api("GET", f"/api/sessions/{sid}/model?parameters=true"))
    assert set(info["frames"]) <= set(full["parameters"])
    for frame in info["frames"]:
        gmm = full["parameters"][frame]
        priors, means, cov = (np.array(gmm[k]) for k in ("priors", "means", "covariances"))
        K, D = info["components"][frame], len(gmm["variables"])
        assert priors.shape == (K,) and means.shape == (K, D) and cov.shape == (K, D, D)
        assert abs(priors.sum() - 1) < 1e-9 and np.all(priors > 0)
        assert np.allclose(cov, cov.transpose(0, 2, 1)) and np.all(np.linalg.eigvalsh(cov) > 0)
        assert gmm["variables"][0] == "t" and 0 <= means[:, 0].min() <= means[:, 0].max() <= longest
    assert api("GET", f"/api/sessions/{sid}/model?parameters=maybe").status_code == 422
