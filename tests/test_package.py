"""The distribution ``rbd-studio``: what the wheel carries, one version, the resources found wherever the
studio is installed, and a missing resource reported as the installation's fault (500), not the client's.

The wheel installed into a clean venv and run from outside the checkout is ``.ci/wheel-smoke`` (in CI).
"""

from __future__ import annotations

import email
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import httpx
import pytest
from test_api import Api

import studio
from studio import resources
from studio.exceptions import ResourceMissing
from studio.sim.robot import Robot, load_robot

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> zipfile.ZipFile:
    out = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr[-3000:]
    (path,) = out.glob("rbd_studio-*.whl")
    return zipfile.ZipFile(path)


def test_one_version_and_the_distribution_name() -> None:
    project = PYPROJECT["project"]
    assert project["name"] == "rbd-studio" and "version" not in project and project["dynamic"] == ["version"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "studio.__version__"}
    assert project["scripts"] == {"studio": "studio.cli:main"}


def test_the_wheel_carries_the_robots_the_pages_and_the_licences(wheel: zipfile.ZipFile) -> None:
    names = set(wheel.namelist())
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "studio").rglob("*.py")}
    assert modules - names == set(), "modules of studio/ missing from the wheel"
    for path in (ROOT / "robots").rglob("*"):
        if path.is_file():
            assert f"studio/_robots/{path.relative_to(ROOT / 'robots').as_posix()}" in names, path
    for path in (ROOT / "frontend_assets").iterdir():
        assert f"studio/_assets/{path.name}" in names, path
    info = f"rbd_studio-{studio.__version__}.dist-info"
    assert f"{info}/licenses/LICENSE" in names
    assert {f"{info}/licenses/robots/{r}/LICENSE" for r in ("hoap2", "hoap3", "robota2")} <= names
    assert "studio/__main__.py" in names and not any(n.startswith(("tests/", "robots/")) for n in names)
    metadata = email.message_from_bytes(wheel.read(f"{info}/METADATA"))
    assert metadata["Name"] == "rbd-studio" and metadata["Version"] == studio.__version__
    assert "studio = studio.cli:main" in wheel.read(f"{info}/entry_points.txt").decode()


def test_python_dash_m_studio_is_the_command() -> None:
    answer = subprocess.run(
        [sys.executable, "-m", "studio", "--version"], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert answer.returncode == 0 and answer.stdout.strip() == f"studio {studio.__version__}"


def test_resources_are_found_in_the_checkout() -> None:
    assert (resources.resource_dir("robots") / "hoap3" / "hoap3.xml").is_file()
    assert (resources.resource_dir("frontend_assets") / "index.html").is_file()
    assert resources.missing_resources() == {}
    with pytest.raises(KeyError, match="resources:"):
        resources.resource_dir("textures")


@pytest.fixture
def no_resources(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    """An installation without robots/ and frontend_assets/ (the wheel of issue 13)."""
    monkeypatch.setattr(resources, "_candidates", lambda name: [tmp_path / "site-packages" / name])
    load_robot.cache_clear()
    yield
    load_robot.cache_clear()


def test_a_missing_resource_names_what_to_do(no_resources: None) -> None:
    with pytest.raises(ResourceMissing, match=r"no robots/ folder .*reinstall"):
        Robot("hoap3")
    assert set(resources.missing_resources()) == {"robots", "frontend_assets"}


def test_a_missing_resource_is_a_500_and_health_says_so(no_resources: None, tmp_path: Path) -> None:
    api = Api(tmp_path / "sessions")
    try:
        health = api("GET", "/api/health")
        assert health.status_code == 500 and health.json()["status"] == "broken"
        assert set(health.json()["missing"]) == {"robots", "frontend_assets"}
        for page in ("/", "/lesson"):
            answer = api("GET", page)
            assert answer.status_code == 500 and "frontend_assets/" in answer.json()["detail"], page
        created = api("POST", "/api/sessions", json={"robot": "hoap3", "arm": "right", "task": "box"})
        assert created.status_code == 500 and "robots/" in created.json()["detail"]
    finally:
        api.close()


def test_health_is_ok_with_every_resource(tmp_path: Path) -> None:
    api = Api(tmp_path / "sessions")
    try:
        answer: httpx.Response = api("GET", "/api/health")
        assert answer.status_code == 200 and answer.json() == {"status": "ok", "version": studio.__version__}
    finally:
        api.close()
