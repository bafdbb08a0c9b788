"""The documentation in the repository: every relative link resolves inside it, none leaves it, and
docs/api.md names every route the server has."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from studio.api.app import create_app

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").glob("*.md")])
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_repository(page: Path) -> None:
    links = [target for target in LINK.findall(page.read_text()) if "://" not in target]
    for target in links:
        path = target.split("#")[0]
        if not path:
            continue
        resolved = (page.parent / path).resolve()
        assert resolved.is_relative_to(ROOT), f"{page.name}: {target} leaves the repository"
        assert resolved.exists(), f"{page.name}: {target} does not exist"
    assert "shared/" not in page.read_text(), f"{page.name} points at the workspace's shared folder"


def _routes() -> set[str]:
    """``METHOD path`` of every HTTP route and ``WS path`` of every websocket of the app."""
    app = create_app()
    found = {
        f"{method.upper()} {path}"
        for path, operations in app.openapi()["paths"].items()
        for method in operations
    }

    def walk(routes: list, prefix: str) -> None:
        for route in routes:
            if hasattr(route, "original_router"):  # an included router (FastAPI >= 0.16x)
                walk(route.original_router.routes, prefix + route.include_context.prefix)
            elif hasattr(route, "methods") and route.methods:
                found.update(f"{m} {prefix}{route.path}" for m in route.methods if m != "HEAD")
            elif type(route).__name__.endswith("WebSocketRoute"):
                found.add(f"WS {prefix}{route.path}")
            elif hasattr(route, "path"):  # a mount (static files)
                found.add(f"GET {prefix}{route.path}/...")

    walk(app.routes, "")
    return found


def test_api_md_names_every_route() -> None:
    text = (ROOT / "docs" / "api.md").read_text()
    named = set()
    for cell in re.findall(r"`((?:GET|POST|PUT|PATCH|DELETE|WS) [^`]+)`", text):
        named.add(cell)
    routes = _routes()
    assert len(routes) > 40
    missing = sorted(routes - named)
    assert not missing, f"docs/api.md does not describe: {missing}"


def test_the_readme_s_python_example_runs(tmp_path: Path) -> None:
    (code,) = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "off"}
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr[-3000:]
    success, trials = run.stdout.splitlines()[-1].split()
    assert success == "True" and int(trials) >= 1  # it got round the wall
    assert (tmp_path / "box.zip").is_file() and any((tmp_path / "sessions").iterdir())


def test_every_operation_has_a_short_unique_id() -> None:
    """What a client generator names its methods after: the route function's name, not FastAPI's
    ``create_session_api_sessions_post``."""
    operations = [op for ops in create_app().openapi()["paths"].values() for op in ops.values()]
    ids = [op["operationId"] for op in operations]
    assert len(ids) == len(set(ids)) and {"create_session", "train", "start_relearning"} <= set(ids)
    assert all(re.fullmatch(r"[a-z][a-z_]*", i) and "_api_" not in i for i in ids), ids


def test_the_api_reference_builds_from_the_docstrings(tmp_path: Path) -> None:
    pytest.importorskip("pdoc")
    build = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "build_reference.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stderr[-3000:]
    for module in (ROOT / "studio").rglob("*.py"):
        parts = module.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if len(parts) > 1 and not any(p.startswith("_") for p in parts):
            assert (tmp_path / Path(*parts[:-1]) / f"{parts[-1]}.html").is_file(), module
    gmm = (tmp_path / "studio" / "learn" / "gmm.html").read_text()
    assert 'id="parameters">Parameters' in gmm and "Gaussian Mixture Model" in gmm  # numpydoc sections
