"""Hardening of the HTTP API (issue 12): owners, GETs that create nothing, framing, strict types, UTF-8,
Allow, reads that never wait for a command, one server per folder, timeouts, leftovers."""

from __future__ import annotations

import asyncio
import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import uvicorn
from fastapi import FastAPI, Request
from test_session import synthetic_demo, toy_rollout

from studio.api.app import create_app
from studio.api.security import SecurityMiddleware, Settings
from studio.serve import header_timeout_protocol, listening_socket

BASE = "http://127.0.0.1:8000"
TOKEN = "classroom-token-42"
ROOT = Path(__file__).resolve().parents[1]


class App:
    """The real app (lifespan entered) with ``settings``, driven from synchronous tests."""

    def __init__(self, settings: Settings) -> None:
        self.loop = asyncio.new_event_loop()
        self.app = create_app(settings, recording=False, rollout=toy_rollout())
        self._lifespan = self.app.router.lifespan_context(self.app)
        self.loop.run_until_complete(self._lifespan.__aenter__())
        self.client = httpx.AsyncClient(
            transport=httpx.ASGITransport(app=self.app), base_url=BASE, timeout=120
        )

    def __call__(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        return self.loop.run_until_complete(self.client.request(method, url, **kwargs))

    def close(self) -> None:
        self.loop.run_until_complete(self.client.aclose())
        self.loop.run_until_complete(self._lifespan.__aexit__(None, None, None))
        self.loop.close()


@pytest.fixture
def local(tmp_path: Path) -> Iterator[App]:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    yield app
    app.close()


@pytest.fixture
def classroom(tmp_path: Path) -> Iterator[App]:
    app = App(Settings(sessions=tmp_path, viser_port=0, token=TOKEN))
    yield app
    app.close()


AUTH = {"authorization": f"Bearer {TOKEN}"}


def test_owner_keys_in_token_mode(classroom: App) -> None:
    alice = classroom("POST", "/api/sessions", json={}, headers=AUTH)
    bob = classroom("POST", "/api/sessions", json={}, headers=AUTH)
    assert alice.status_code == bob.status_code == 201
    a, b = alice.json(), bob.json()
    as_alice = {**AUTH, "x-owner-key": a["owner_key"]}
    as_bob = {**AUTH, "x-owner-key": b["owner_key"]}
    again = classroom("POST", "/api/sessions", json={}, headers=as_alice).json()
    assert again["owner_key"] == a["owner_key"]  # one key owns all of a client's sessions
    assert {s["id"] for s in classroom("GET", "/api/sessions", headers=as_alice).json()} == {
        a["id"],
        again["id"],
    }
    assert classroom("GET", "/api/sessions", headers=AUTH).json() == []  # no key: no session listed
    assert classroom("GET", f"/api/sessions/{a['id']}", headers=as_alice).status_code == 200
    for headers in (as_bob, AUTH):
        assert classroom("GET", f"/api/sessions/{a['id']}", headers=headers).status_code == 403
        auto = classroom(
            "POST", f"/api/sessions/{a['id']}/demonstrations/auto", json={"count": 1}, headers=headers
        )
        assert auto.status_code == 403
        assert classroom("DELETE", f"/api/sessions/{a['id']}", headers=headers).status_code == 403
    watch = {**AUTH, "x-watch-key": classroom.app.state.manager.watch_key(a["id"])}
    assert classroom("GET", f"/api/sessions/{a['id']}", headers=watch).status_code == 200
    assert classroom("GET", f"/api/sessions/{b['id']}", headers=watch).status_code == 403  # that one only
    assert (
        classroom("PUT", f"/api/sessions/{a['id']}/scene", json={"objects": []}, headers=watch).status_code
        == 403
    )
    assert classroom("DELETE", f"/api/sessions/{a['id']}", headers=as_alice).status_code == 204
    assert classroom("GET", f"/api/sessions/{'0' * 12}", headers=as_alice).status_code == 404


def test_loopback_scripts_need_no_key(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    assert local("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(0.1)).status_code == 201
    assert [s["id"] for s in local("GET", "/api/sessions").json()] == [sid]
    assert local("DELETE", f"/api/sessions/{sid}").status_code == 204


@pytest.mark.parametrize("site", [None, "none", "same-origin", "same-site", "cross-site"])
def test_no_get_creates_a_session(local: App, site: str | None) -> None:
    headers = {} if site is None else {"sec-fetch-site": site, "sec-fetch-dest": "document"}
    for dest in ("document", "image", "iframe"):
        response = local("GET", "/viser/", headers={**headers, "sec-fetch-dest": dest} if site else headers)
        if site in ("cross-site", "same-site"):
            assert response.status_code == 303 and response.headers["location"] == "/"
        else:  # the page that asks for a session by POST; it makes none itself
            assert response.status_code == 200 and b'fetch("/viser/", {method: "POST"' in response.content
            assert "set-cookie" not in response.headers
    assert local("GET", "/api/sessions").json() == []
    assert local("GET", "/viser", headers=headers).status_code in (200, 303)
    assert local("GET", "/api/sessions").json() == []


def test_the_start_page_posts_for_a_session_from_its_own_origin(local: App) -> None:
    assert local("POST", "/viser/").status_code == 403  # no Origin: not the studio's page
    assert local("POST", "/viser/", headers={"origin": "http://evil.test"}).status_code == 403
    assert local("GET", "/api/sessions").json() == []
    own = local("POST", "/viser/", headers={"origin": BASE, "accept": "application/json"})
    assert own.status_code == 201 and own.json()["url"].startswith("/viser/s/")
    assert "studio_owner=" in own.headers["set-cookie"] and "HttpOnly" in own.headers["set-cookie"]
    form = local("POST", "/viser/", headers={"origin": BASE})  # the page's form, without scripts
    assert form.status_code == 303 and form.headers["location"].startswith("/viser/s/")
    assert len(local("GET", "/api/sessions").json()) == 2
    page = local("GET", own.json()["url"])
    assert page.status_code == 200 and b"<html" in page.content[:500].lower()


def test_pages_may_be_framed_only_by_the_studio(local: App) -> None:
    for url in ("/", "/api/health", "/api/sessions", "/nowhere"):
        assert local("GET", url).headers["content-security-policy"] == "frame-ancestors 'self'", url


def test_the_token_leaves_the_url_after_the_first_visit(classroom: App) -> None:
    first = classroom("GET", "/?token=" + TOKEN + "&lang=en")
    assert first.status_code == 303 and first.headers["location"] == "/?lang=en"
    assert f"studio_token={TOKEN}" in first.headers["set-cookie"]
    url = classroom("GET", "/api/studio-url", headers=AUTH).json()["url"]
    assert TOKEN not in url


@pytest.mark.parametrize(
    ("url", "body", "field"),
    [
        ("demonstrations/auto", {"count": True}, "count"),
        ("demonstrations/auto", {"count": "2"}, "count"),
        ("relearning", {"budget": "200"}, "budget"),
        ("relearning", {"stop_on_success": 1}, "stop_on_success"),
        ("model", {"seed": 1.5}, "seed"),
    ],
)
def test_strict_types_are_refused_naming_the_field(local: App, url: str, body: dict, field: str) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    response = local("POST", f"/api/sessions/{sid}/{url}", json=body)
    assert response.status_code == 422 and response.json()["detail"].startswith(field), response.text
    assert local("GET", f"/api/sessions/{sid}").json()["demonstrations"] == []


def test_invalid_utf8_is_named(local: App) -> None:
    response = local(
        "POST", "/api/sessions", content=b'{"robot": "\xff"}', headers={"content-type": "application/json"}
    )
    assert response.status_code == 400 and response.json()["detail"].startswith("body: not valid UTF-8")


def test_allow_lists_every_method_of_the_address(local: App) -> None:
    options = local("OPTIONS", "/api/sessions")
    assert options.status_code == 204 and options.headers["allow"] == "GET, OPTIONS, POST"
    wrong = local("PUT", "/api/sessions")
    assert wrong.status_code == 405 and wrong.headers["allow"] == "GET, OPTIONS, POST"
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    assert local("POST", f"/api/sessions/{sid}").headers["allow"] == "DELETE, GET, OPTIONS, PATCH"


def test_stopping_a_too_short_recording_keeps_recording(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    assert local("POST", f"/api/sessions/{sid}/recording/start").status_code == 200
    short = local("POST", f"/api/sessions/{sid}/recording/stop")
    assert short.status_code == 422 and "recording" in short.json()["detail"]
    assert local("GET", f"/api/sessions/{sid}/recording").json()["recording"] is True
    hand = local("GET", f"/api/sessions/{sid}/recording").json()["hand"]
    local("POST", f"/api/sessions/{sid}/recording/target", json={"position": hand, "dt": 0.2})
    assert local("POST", f"/api/sessions/{sid}/recording/stop").status_code == 201


def hold_lock(app: App, session_id: str) -> tuple[threading.Event, threading.Thread]:
    """A thread holding session ``session_id``'s lock (already taken on return) until the event is set."""
    session = app.app.state.manager.get(session_id)
    held, release = threading.Event(), threading.Event()

    def command() -> None:
        with session.lock:
            held.set()
            release.wait(120)

    worker = threading.Thread(target=command)
    worker.start()
    assert held.wait(30)
    return release, worker


def test_reads_answer_while_another_session_runs_a_command(local: App) -> None:
    busy = local("POST", "/api/sessions", json={}).json()["id"]
    other = local("POST", "/api/sessions", json={}).json()["id"]
    release, worker = hold_lock(local, busy)
    try:
        started = time.monotonic()
        assert local("GET", "/api/sessions").status_code == 200
        assert local("GET", f"/api/sessions/{busy}").status_code == 200
        assert local("GET", f"/api/sessions/{other}").status_code == 200
        assert time.monotonic() - started < 1.0
    finally:
        release.set()
        worker.join(30)


def test_a_poisoned_import_answers_422_and_the_listing_stays_200(local: App, tmp_path: Path) -> None:
    import io
    import zipfile

    sid = local("POST", "/api/sessions", json={}).json()["id"]
    exported = zipfile.ZipFile(io.BytesIO(local("GET", f"/api/sessions/{sid}/export").content))
    members = {name: exported.read(name) for name in exported.namelist()}
    meta = json.loads(members["session.json"])
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        z.writestr("session.json", json.dumps({**meta, "model": {}}))
    assert local("POST", "/api/sessions/import", content=buffer.getvalue()).status_code == 422
    assert [s["id"] for s in local("GET", "/api/sessions").json()] == [sid]


def test_leftovers_of_a_crash_are_removed_at_start(tmp_path: Path) -> None:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    sid = app("POST", "/api/sessions", json={}).json()["id"]
    app.close()
    (tmp_path / ".import-abc").mkdir()
    (tmp_path / ".import-abc" / "session.json").write_text("{}")
    (tmp_path / sid / ".tmp-x.json").write_text("half")
    (tmp_path / sid / "demonstrations").mkdir(exist_ok=True)
    (tmp_path / sid / "demonstrations" / ".tmp-y.npz").write_bytes(b"half")
    App(Settings(sessions=tmp_path, viser_port=0)).close()
    left = [p.name for p in tmp_path.rglob(".*") if p.name.startswith((".import-", ".tmp-"))]
    assert left == []


def test_a_second_server_on_the_same_folder_refuses(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "off"}
    command = [sys.executable, "-m", "studio.serve", "--sessions", str(tmp_path), "--port", "0"]
    first = subprocess.Popen(
        [*command, "--viser-port", "0"], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT
    )
    try:
        assert "RbD Studio: open" in (first.stdout.readline() if first.stdout else "")
        second = subprocess.run(
            [*command, "--viser-port", "0"], capture_output=True, text=True, timeout=120, env=env, cwd=ROOT
        )
        assert second.returncode != 0 and f"process {first.pid}" in second.stderr, second.stderr
    finally:
        first.terminate()
        first.wait(60)


def test_the_token_can_come_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    import argparse

    from studio.serve import add_serve_arguments, settings_from_args

    monkeypatch.setenv("STUDIO_TOKEN", TOKEN)
    args = add_serve_arguments(argparse.ArgumentParser()).parse_args(["--host", "0.0.0.0"])
    assert settings_from_args(args).token == TOKEN


def _serve_in_thread(settings: Settings) -> tuple[Any, int]:
    app = FastAPI()

    @app.post("/api/echo")
    async def echo(request: Request) -> dict[str, int]:
        return {"received": len(await request.body())}

    sock = listening_socket(settings)
    config = uvicorn.Config(
        SecurityMiddleware(app, settings=settings),
        log_level="warning",
        http=header_timeout_protocol(settings.header_timeout),
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    return server, sock.getsockname()[1]


def test_slow_headers_and_bodies_time_out() -> None:
    settings = Settings(port=0, header_timeout=0.5, body_timeout=0.5)
    server, port = _serve_in_thread(settings)
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=30) as slow:
            slow.sendall(b"POST /api/echo HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # the headers never end
            started = time.monotonic()
            assert slow.recv(1024) == b"" and time.monotonic() - started < 20
        with socket.create_connection(("127.0.0.1", port), timeout=30) as slow:
            slow.sendall(b"POST /api/echo HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 10\r\n\r\n{}")
            assert slow.recv(1024).startswith(b"HTTP/1.1 408")
        fast = httpx.post(f"http://127.0.0.1:{port}/api/echo", content=b"{}", timeout=30)
        assert fast.json() == {"received": 2}
    finally:
        server.should_exit = True


def test_a_damaged_session_is_listed_and_deleted_after_a_restart(tmp_path: Path) -> None:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    good = app("POST", "/api/sessions", json={}).json()["id"]
    bad = app("POST", "/api/sessions", json={}).json()["id"]
    app.close()
    (tmp_path / bad / "session.json").write_text('{"schema_version": 1, "robot": []}')
    app = App(Settings(sessions=tmp_path, viser_port=0))
    try:
        listing = app("GET", "/api/sessions")
        assert listing.status_code == 200
        damaged = {s["id"]: s["damaged"] for s in listing.json()}
        assert damaged[good] is None and "robot" in damaged[bad]
        assert app("GET", f"/api/sessions/{bad}").json()["damaged"] == damaged[bad]
        assert app("POST", f"/api/sessions/{bad}/demonstrations/auto", json={}).status_code == 409
        assert app("DELETE", f"/api/sessions/{bad}").status_code == 204
        assert [s["id"] for s in app("GET", "/api/sessions").json()] == [good]
    finally:
        app.close()
