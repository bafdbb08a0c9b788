"""Server settings and the ASGI guard in front of every HTTP request and websocket of the studio.

A web page the user happens to visit must not be able to drive the local studio. :class:`SecurityMiddleware`
refuses, in this order, for ``http`` and ``websocket`` scopes alike:

1. a ``Host`` header that is not an address the studio serves (DNS rebinding; Jupyter guards the same way),
2. an ``Origin`` header from another site (requests without ``Origin``, as curl sends them, are allowed),
3. a missing or wrong token, when one is configured: ``Authorization: Bearer <token>``, a ``token`` query
   parameter or the ``studio_token`` cookie (set when the page is visited as ``/?token=...``),
4. an HTTP request body over the size cap (413), one that stops coming for ``body_timeout`` seconds (408),
   or a JSON body that is not UTF-8 (400, naming the body).

Every page may be framed by the studio's own pages only (``Content-Security-Policy: frame-ancestors 'self'``).
A page visited as ``?token=...`` sets the token cookie and is redirected to the same address without the
token, so the token stays out of the browser's history, its address bar and the pages' links.

Every refusal is JSON ``{"detail": "..."}``; a refused websocket gets the HTTP response when the server
supports the websocket denial extension, else it is closed before it is accepted (the server answers 403).
"""

from __future__ import annotations

import asyncio
import json
import logging
import secrets
from collections.abc import Awaitable, Callable, MutableMapping
from http.cookies import CookieError, SimpleCookie
from typing import Any
from urllib.parse import parse_qs, quote, urlencode

from studio.api.settings import Settings
from studio.api.settings import is_loopback as is_loopback

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

TOKEN_COOKIE = "studio_token"
FRAME_HEADERS = [
    (b"content-security-policy", b"frame-ancestors 'self'"),
    (b"x-frame-options", b"SAMEORIGIN"),
]
"""Sent with every HTTP response: no other site may frame the studio's pages (clickjacking)."""
_log = logging.getLogger(__name__)


class SecurityMiddleware:
    """Pure ASGI middleware applying :class:`Settings` to every ``http`` and ``websocket`` scope."""

    def __init__(self, app: ASGIApp, settings: Settings) -> None:
        self.app = app
        self.settings = settings

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        refusal = self._refusal(headers, query)
        if refusal is not None:
            status, detail = refusal
            _log.warning("refused %s %s: %s", scope["type"], scope.get("path"), detail)
            await _refuse(scope, receive, send, status, detail)
            return
        if scope["type"] == "websocket":
            await self.app(scope, receive, send)
            return
        send = _with_headers(send, FRAME_HEADERS)
        if self.settings.token is not None and query.get("token") and _is_page(scope):
            await _redirect_without_token(scope, send, self.settings.token)
            return
        if "content-length" not in headers and "transfer-encoding" not in headers:
            # No body (RFC 9112 6.3): nothing to read, cap or wait for.
            await self.app(scope, receive, self._with_token_cookie(send, query))
            return
        limit = self.settings.max_body_bytes
        if scope.get("path") in self.settings.upload_paths:
            limit = self.settings.max_upload_bytes
        if not headers.get("content-length", "0").isdigit():
            await _refuse(scope, receive, send, 400, "Content-Length header is not a byte count")
            return
        try:
            body = await _read_body(headers, receive, limit, self.settings.body_timeout)
        except TimeoutError:
            await _refuse(scope, receive, send, 408, "request body: none came for too long")
            return
        if body is None:
            await _refuse(scope, receive, send, 413, f"request body over {limit} bytes")
            return
        bad_text = None if scope.get("path") in self.settings.upload_paths else _not_utf8(headers, body)
        if bad_text is not None:
            await _refuse(scope, receive, send, 400, bad_text)
            return
        await self.app(scope, _replay(body, receive), self._with_token_cookie(send, query))

    def _with_token_cookie(self, send: Send, query: dict[str, list[str]]) -> Send:
        """``send`` setting the token cookie when the request carried the token in its query."""
        if self.settings.token is not None and query.get("token"):
            return _with_cookie(send, self.settings.token)
        return send

    def _refusal(self, headers: dict[str, str], query: dict[str, list[str]]) -> tuple[int, str] | None:
        host = headers.get("host")
        if not host:
            return 400, "Host header missing"
        if not self.settings.host_allowed(host):
            return 403, f"Host {host[:100]!r} is not an address this studio serves"
        origin = headers.get("origin")
        if origin is not None and not self.settings.origin_allowed(origin, host):
            return (
                403,
                f"Origin {origin[:100]!r} is not the studio's own page: cross-origin requests are refused",
            )
        if self.settings.token is not None and not _token_ok(self.settings.token, headers, query):
            return 401, "token missing or wrong: send 'Authorization: Bearer <token>' or open /?token=<token>"
        return None


def _token_ok(token: str, headers: dict[str, str], query: dict[str, list[str]]) -> bool:
    candidates = []
    scheme, _, value = headers.get("authorization", "").partition(" ")
    if scheme.lower() == "bearer":
        candidates.append(value.strip())
    candidates += query.get("token", [])
    try:
        cookie = SimpleCookie(headers.get("cookie", ""))
    except CookieError:
        cookie = SimpleCookie()
    if TOKEN_COOKIE in cookie:
        candidates.append(cookie[TOKEN_COOKIE].value)
    expected = token.encode()
    return any(secrets.compare_digest(c.encode("utf-8", "replace"), expected) for c in candidates)


async def _read_body(headers: dict[str, str], receive: Receive, limit: int, timeout: float) -> bytes | None:
    """The whole request body, or None if it is over ``limit`` bytes (told by Content-Length or counted);
    :class:`TimeoutError` if no part of it comes for ``timeout`` seconds."""
    if int(headers.get("content-length", "0")) > limit:
        return None
    chunks, size = [], 0
    while True:
        message = await asyncio.wait_for(receive(), timeout)
        if message["type"] != "http.request":
            break
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
        if not message.get("more_body", False):
            break
    return b"".join(chunks)


def _not_utf8(headers: dict[str, str], body: bytes) -> str | None:
    """Why a JSON (or text) body cannot be read as UTF-8, naming the body and the byte; None if it can."""
    kind = headers.get("content-type", "application/json" if body else "").split(";")[0].strip().lower()
    if not body or not (kind.endswith("json") or kind.startswith("text/")):
        return None
    try:
        body.decode("utf-8")
    except UnicodeDecodeError as error:
        return f"body: not valid UTF-8 (byte {error.start} is {body[error.start]:#04x}); send JSON in UTF-8"
    return None


def _is_page(scope: Scope) -> bool:
    """A browser page (GET or HEAD outside ``/api/``), which may carry the first visit's ``?token=``."""
    return scope.get("method") in ("GET", "HEAD") and not str(scope.get("path", "")).startswith("/api/")


async def _redirect_without_token(scope: Scope, send: Send, token: str) -> None:
    """303 to the same page without ``token`` in its query, setting the token cookie."""
    pairs = parse_qs(scope.get("query_string", b"").decode("latin-1"), keep_blank_values=True)
    rest = urlencode([(k, v) for k, values in pairs.items() if k != "token" for v in values])
    location = quote(str(scope.get("path", "/")), safe="/") + (f"?{rest}" if rest else "")
    cookie = f"{TOKEN_COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict".encode("latin-1")
    headers = [(b"location", location.encode("latin-1")), (b"set-cookie", cookie), (b"content-length", b"0")]
    await send({"type": "http.response.start", "status": 303, "headers": headers})
    await send({"type": "http.response.body", "body": b""})


def _with_headers(send: Send, extra: list[tuple[bytes, bytes]]) -> Send:
    async def send_with_headers(message: Message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), *extra]}
        await send(message)

    return send_with_headers


def _replay(body: bytes, receive: Receive) -> Receive:
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replay


def _with_cookie(send: Send, token: str) -> Send:
    cookie = f"{TOKEN_COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict".encode("latin-1")

    async def send_with_cookie(message: Message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), (b"set-cookie", cookie)]}
        await send(message)

    return send_with_cookie


async def _refuse(scope: Scope, receive: Receive, send: Send, status: int, detail: str) -> None:
    body = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    if status == 401:
        headers.append((b"www-authenticate", b"Bearer"))
    if scope["type"] == "http":
        await send({"type": "http.response.start", "status": status, "headers": headers})
        await send({"type": "http.response.body", "body": body})
        return
    await receive()  # websocket.connect
    if "websocket.http.response" in scope.get("extensions", {}):
        await send({"type": "websocket.http.response.start", "status": status, "headers": headers})
        await send({"type": "websocket.http.response.body", "body": body})
    else:
        await send({"type": "websocket.close", "code": 1008, "reason": detail[:120]})
