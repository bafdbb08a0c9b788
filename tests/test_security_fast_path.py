"""A request without a body (no Content-Length, no Transfer-Encoding: RFC 9112 6.3) goes to the app
without the security middleware reading, capping or waiting for a body; one with a body is still read
under the body timeout."""

import asyncio
import tempfile

from studio.api.security import SecurityMiddleware, Settings


def _call(method: str, extra_headers: list[tuple[bytes, bytes]]) -> int:
    async def slow_receive() -> dict:
        await asyncio.sleep(1.0)  # the body's first part, ten times the timeout late
        return {"type": "http.request", "body": b"hello", "more_body": False}

    async def app(scope, receive, send) -> None:
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b""})

    sent: list[dict] = []

    async def send(message: dict) -> None:
        sent.append(message)

    scope = {"type": "http", "method": method, "path": "/api/echo", "query_string": b"",
             "headers": [(b"host", b"127.0.0.1:8000"), *extra_headers]}  # fmt: skip
    settings = Settings(sessions=tempfile.mkdtemp(), body_timeout=0.1)
    asyncio.run(SecurityMiddleware(app, settings)(scope, slow_receive, send))
    start = sent[0]
    assert (b"x-frame-options", b"SAMEORIGIN") in start["headers"]  # the frame headers on both paths
    return start["status"]


def test_a_request_without_a_body_is_not_waited_for() -> None:
    assert _call("GET", []) == 200


def test_a_request_with_a_body_is_still_read_under_the_timeout() -> None:
    assert _call("POST", [(b"content-length", b"5")]) == 408
    assert _call("POST", [(b"transfer-encoding", b"chunked")]) == 408
