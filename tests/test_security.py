"""Tests of studio.api.security on a tiny FastAPI app: Host, Origin, token, body cap, websockets, settings."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Any

import httpx
import pytest
from fastapi import FastAPI, Request, WebSocket
from starlette.testclient import TestClient, WebSocketDenialResponse

from studio.api.security import SecurityMiddleware, Settings, is_loopback
from studio.exceptions import InvalidInput

BASE = "http://127.0.0.1:8000"
WS = "ws://127.0.0.1:8000"
TOKEN = "s3cret-token-0123"


def make_app(settings: Settings) -> FastAPI:
    app = FastAPI()

    @app.get("/api/health")
    def health() -> dict[str, str]:
        return {"status": "ok"}

    @app.post("/api/echo")
    @app.post("/api/sessions/import")
    async def echo(request: Request) -> dict[str, int]:
        return {"received": len(await request.body())}

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        await websocket.accept()
        await websocket.send_text("hello")
        await websocket.close()

    app.add_middleware(SecurityMiddleware, settings=settings)
    return app


def call(settings: Settings, method: str, url: str, **kwargs: Any) -> httpx.Response:
    async def run() -> httpx.Response:
        transport = httpx.ASGITransport(app=make_app(settings))
        async with httpx.AsyncClient(transport=transport, base_url=BASE) as client:
            return await client.request(method, url, **kwargs)

    return asyncio.run(run())


def test_plain_request_passes() -> None:
    response = call(Settings(), "GET", "/api/health")
    assert response.status_code == 200 and response.json() == {"status": "ok"}


@pytest.mark.parametrize(
    ("host", "status"),
    [("127.0.0.1:8000", 200), ("localhost:8000", 200), ("[::1]:8000", 200), ("LOCALHOST:8000", 200),
     ("evil.example:8000", 403), ("127.0.0.1:9999", 403), ("127.0.0.1", 403), ("evil.example", 403),
     ("127.0.0.1:8000@evil.example", 403), ("", 400)],
)  # fmt: skip
def test_host_header_checked(host: str, status: int) -> None:
    response = call(Settings(), "GET", "/api/health", headers={"host": host})
    assert response.status_code == status
    if status != 200:
        assert "Host" in response.json()["detail"]


def test_host_rules_for_other_settings() -> None:
    proxy = Settings(allowed_hosts=("studio.example.org",))
    assert call(proxy, "GET", "/api/health", headers={"host": "studio.example.org"}).status_code == 200
    anywhere = Settings(host="0.0.0.0", token=TOKEN)
    auth = {"authorization": f"Bearer {TOKEN}"}
    assert (
        call(anywhere, "GET", "/api/health", headers={"host": "192.168.1.5:8000", **auth}).status_code == 200
    )
    any_port = Settings(port=0)
    assert call(any_port, "GET", "/api/health", headers={"host": "127.0.0.1:54321"}).status_code == 200
    assert call(any_port, "GET", "/api/health", headers={"host": "evil.example:54321"}).status_code == 403


@pytest.mark.parametrize(
    ("origin", "status"),
    [("http://127.0.0.1:8000", 200), ("http://localhost:8080", 200), ("http://127.0.0.1:8080", 200),
     ("http://evil.example", 403), ("https://evil.example:8000", 403), ("null", 403),
     ("http://127.0.0.1:8000.evil.example", 403), ("http://localhost:8001", 403), ("file://", 403)],
)  # fmt: skip
def test_cross_origin_refused(origin: str, status: int) -> None:
    response = call(Settings(), "POST", "/api/echo", headers={"origin": origin}, content=b"{}")
    assert response.status_code == status
    if status == 403:
        assert "cross-origin" in response.json()["detail"]


@pytest.mark.parametrize(
    ("kwargs", "status"),
    [({}, 401), ({"headers": {"authorization": "Bearer wrong-token"}}, 401),
     ({"headers": {"authorization": TOKEN}}, 401), ({"headers": {"authorization": f"Bearer {TOKEN}"}}, 200),
     ({"headers": {"authorization": f"bearer {TOKEN}"}}, 200), ({"params": {"token": "wrong"}}, 401),
     ({"params": {"token": TOKEN}}, 200), ({"headers": {"cookie": f"studio_token={TOKEN}"}}, 200),
     ({"headers": {"cookie": "studio_token=wrong"}}, 401)],
)  # fmt: skip
def test_token_required(kwargs: dict[str, Any], status: int) -> None:
    response = call(Settings(token=TOKEN), "GET", "/api/health", **kwargs)
    assert response.status_code == status
    if status == 401:
        assert response.headers["www-authenticate"] == "Bearer" and "token" in response.json()["detail"]


def test_token_in_query_sets_cookie() -> None:
    response = call(Settings(token=TOKEN), "GET", "/api/health", params={"token": TOKEN})
    cookie = response.headers["set-cookie"]
    assert (
        cookie.startswith(f"studio_token={TOKEN};") and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    )
    plain = call(Settings(token=TOKEN), "GET", "/api/health", headers={"authorization": f"Bearer {TOKEN}"})
    assert "set-cookie" not in plain.headers


def test_body_size_capped() -> None:
    settings = Settings(max_body_bytes=1024, max_upload_bytes=4096)
    ok = call(settings, "POST", "/api/echo", content=b"x" * 1024)
    assert ok.status_code == 200 and ok.json() == {"received": 1024}  # The body reaches the app whole.
    over = call(settings, "POST", "/api/echo", content=b"x" * 1025)
    assert over.status_code == 413 and over.json() == {"detail": "request body over 1024 bytes"}

    async def chunks() -> AsyncIterator[bytes]:  # No Content-Length: the middleware counts.
        for _ in range(3):
            yield b"x" * 600

    assert call(settings, "POST", "/api/echo", content=chunks()).status_code == 413
    upload = call(settings, "POST", "/api/sessions/import", content=b"x" * 3000)
    assert upload.status_code == 200 and upload.json() == {"received": 3000}
    assert call(settings, "POST", "/api/sessions/import", content=b"x" * 5000).status_code == 413
    bad_length = call(settings, "POST", "/api/echo", headers={"content-length": "-1"}, content=b"")
    assert bad_length.status_code == 400 and "Content-Length" in bad_length.json()["detail"]


def test_unauthorised_large_body_is_refused_before_reading() -> None:
    response = call(Settings(token=TOKEN, max_body_bytes=1024), "POST", "/api/echo", content=b"x" * 5000)
    assert response.status_code == 401


def test_websocket_origin_and_token() -> None:
    client = TestClient(make_app(Settings(token=TOKEN)), base_url=BASE)
    with client.websocket_connect(f"{WS}/ws?token={TOKEN}", headers={"origin": BASE}) as ws:
        assert ws.receive_text() == "hello"
    with client.websocket_connect(f"{WS}/ws", headers={"cookie": f"studio_token={TOKEN}"}) as ws:
        assert ws.receive_text() == "hello"
    with pytest.raises(WebSocketDenialResponse) as refused:
        with client.websocket_connect(f"{WS}/ws?token={TOKEN}", headers={"origin": "http://evil.example"}):
            pass
    assert refused.value.status_code == 403 and "cross-origin" in refused.value.json()["detail"]
    with pytest.raises(WebSocketDenialResponse) as refused:
        with client.websocket_connect(f"{WS}/ws", headers={"origin": BASE}):
            pass
    assert refused.value.status_code == 401
    with pytest.raises(WebSocketDenialResponse) as refused:
        with client.websocket_connect(f"ws://evil.example:8000/ws?token={TOKEN}"):
            pass
    assert refused.value.status_code == 403 and "Host" in refused.value.json()["detail"]


def test_websocket_refused_without_denial_extension() -> None:
    """A server without the denial extension: the socket is closed before it is accepted (HTTP 403)."""
    app = SecurityMiddleware(make_app(Settings()), Settings())
    sent: list[dict[str, Any]] = []
    scope = {
        "type": "websocket",
        "path": "/ws",
        "headers": [(b"host", b"127.0.0.1:8000"), (b"origin", b"http://x.y")],
    }

    async def receive() -> dict[str, Any]:
        return {"type": "websocket.connect"}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    asyncio.run(app(scope, receive, send))
    assert [m["type"] for m in sent] == ["websocket.close"] and sent[0]["code"] == 1008


def test_missing_host_header_is_400() -> None:
    app = SecurityMiddleware(make_app(Settings()), Settings())
    sent: list[dict[str, Any]] = []

    async def receive() -> dict[str, Any]:
        return {"type": "http.request", "body": b"", "more_body": False}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    asyncio.run(app({"type": "http", "method": "GET", "path": "/api/health", "headers": []}, receive, send))
    assert sent[0]["status"] == 400 and b"Host header missing" in sent[1]["body"]


@pytest.mark.parametrize(
    ("host", "loopback"),
    [("127.0.0.1", True), ("127.1.2.3", True), ("localhost", True), ("::1", True), ("[::1]", True),
     ("0.0.0.0", False), ("::", False), ("192.168.1.5", False), ("example.org", False), ("", False)],
)  # fmt: skip
def test_is_loopback(host: str, loopback: bool) -> None:
    assert is_loopback(host) is loopback


def test_settings_validation() -> None:
    with pytest.raises(InvalidInput, match="--token") as error:
        Settings(host="0.0.0.0")
    assert error.value.field == "token"
    exposed = Settings(host="0.0.0.0", token=TOKEN)
    assert exposed.token == TOKEN and "0.0.0.0:8000" in (exposed.exposure_warning() or "")
    assert Settings().exposure_warning() is None
    for kwargs, field in [
        ({"port": 70000}, "port"), ({"viser_port": -1}, "viser_port"), ({"port": True}, "port"),
        ({"token": "short"}, "token"), ({"token": "has a space"}, "token"), ({"host": "a/b"}, "host"),
        ({"max_body_bytes": 10}, "max_body_bytes"),
    ]:  # fmt: skip
        with pytest.raises(InvalidInput) as error:
            Settings(**kwargs)
        assert error.value.field == field


def test_settings_sessions_default(monkeypatch: pytest.MonkeyPatch, tmp_path: Any) -> None:
    monkeypatch.setenv("STUDIO_SESSIONS", str(tmp_path))
    assert Settings().sessions == tmp_path
    assert Settings(sessions="elsewhere").sessions.name == "elsewhere"  # type: ignore[arg-type]
