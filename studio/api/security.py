"""Server settings and the ASGI guard in front of every HTTP request and websocket of the studio.

A web page the user happens to visit must not be able to drive the local studio. :class:`SecurityMiddleware`
refuses, in this order, for ``http`` and ``websocket`` scopes alike:

1. a ``Host`` header that is not an address the studio serves (DNS rebinding; Jupyter guards the same way),
2. an ``Origin`` header from another site (requests without ``Origin``, as curl sends them, are allowed),
3. a missing or wrong token, when one is configured: ``Authorization: Bearer <token>``, a ``token`` query
   parameter or the ``studio_token`` cookie (set when the page is visited as ``/?token=...``),
4. an HTTP request body over the size cap (413).

Every refusal is JSON ``{"detail": "..."}``; a refused websocket gets the HTTP response when the server
supports the websocket denial extension, else it is closed before it is accepted (the server answers 403).
"""

from __future__ import annotations

import ipaddress
import json
import logging
import re
import secrets
from collections.abc import Awaitable, Callable, MutableMapping
from dataclasses import dataclass, field
from http.cookies import CookieError, SimpleCookie
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

from studio.exceptions import InvalidInput
from studio.session.manager import default_root

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

TOKEN_COOKIE = "studio_token"
_WILDCARD_HOSTS = ("0.0.0.0", "::", "")
_log = logging.getLogger(__name__)


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (``127.0.0.0/8``, ``::1``, with or without brackets)."""
    name = host.strip().strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def _split_host(value: str) -> tuple[str, int | None]:
    """``"name:port"`` or ``"[v6]:port"`` or ``"name"`` -> ``(lowercase name, port or None)``."""
    match = re.fullmatch(r"(\[[0-9a-fA-F:.]+\]|[^:\[\]]+)(?::(\d{1,5}))?", value.strip())
    if match is None:
        return "", None
    return match.group(1).lower(), int(match.group(2)) if match.group(2) else None


def _check_port(value: object, name: str) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 65535:
        raise InvalidInput(
            f"{name} must be an integer in 0..65535 (0 picks a free port), got {value!r}", field=name
        )


@dataclass(frozen=True)
class Settings:
    """Settings of ``studio serve``, validated on construction (:class:`InvalidInput` names the field).

    Parameters
    ----------
    host : str, default "127.0.0.1"
        Address to listen on. Anything but loopback requires ``token`` (``--token``).
    port, viser_port : int, default 8000, 8080
        Ports of the API and of the viser 3-D studio; 0 picks a free port (any port is then accepted in
        ``Host``).
    sessions : Path, default ``$STUDIO_SESSIONS`` or ``./sessions``
        Directory of the session store.
    token : str or None
        Bearer token required on every request and websocket when set (at least 8 characters).
    max_body_bytes : int, default 1 MiB
        Request body cap; ``upload_paths`` get ``max_upload_bytes`` instead.
    allowed_hosts : tuple of str
        Extra ``Host`` names accepted on any port (a reverse proxy's public name).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 8080
    sessions: Path = field(default_factory=default_root)
    token: str | None = None
    max_body_bytes: int = 1 << 20
    max_upload_bytes: int = 64 << 20
    upload_paths: tuple[str, ...] = ("/api/sessions/import",)
    allowed_hosts: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.host, str) or re.search(r"[\s/]", self.host):
            raise InvalidInput(f"host must be a host name or IP address, got {self.host!r}", field="host")
        _check_port(self.port, "port")
        _check_port(self.viser_port, "viser_port")
        object.__setattr__(self, "sessions", Path(self.sessions))
        if self.token is not None and (
            not isinstance(self.token, str) or not re.fullmatch(r"\S{8,}", self.token)
        ):
            raise InvalidInput("token (--token) must be at least 8 characters without spaces", field="token")
        if self.token is None and not is_loopback(self.host):
            raise InvalidInput(
                f"host {self.host!r} is not loopback: give --token so that only people with the token "
                'can drive the studio (for instance --token "$(openssl rand -hex 16)")',
                field="token",
            )
        for name in ("max_body_bytes", "max_upload_bytes"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1024:
                raise InvalidInput(f"{name} must be an integer >= 1024, got {value!r}", field=name)

    def exposure_warning(self) -> str | None:
        """The warning ``studio serve`` prints when it listens beyond this computer (None on loopback)."""
        if is_loopback(self.host):
            return None
        return (
            f"warning: the studio listens on {self.host}:{self.port}, reachable from other computers; "
            "every request needs the token"
        )

    def host_allowed(self, value: str) -> bool:
        """True if ``value`` (a ``Host`` header or an origin's ``host:port``) names this server."""
        name, port = _split_host(value)
        if not name:
            return False
        if name in {h.lower() for h in self.allowed_hosts}:
            return True
        if name not in self._served_names():
            return self.host in _WILDCARD_HOSTS and not self.allowed_hosts
        return self.port == 0 or port == self.port or (port is None and self.port == 80)

    def _served_names(self) -> set[str]:
        own = self.host.lower() if ":" not in self.host else f"[{self.host.strip('[]').lower()}]"
        return {"127.0.0.1", "localhost", "[::1]", own, *(h.lower() for h in self.allowed_hosts)}

    def origin_allowed(self, origin: str, host_header: str) -> bool:
        """True for the studio's own page: same origin as ``host_header``, or the viser studio's port."""
        parts = urlsplit(origin)
        if parts.scheme not in ("http", "https") or not parts.netloc:
            return False
        if parts.netloc.lower() == host_header.lower():
            return True
        name, port = _split_host(parts.netloc)
        return port == self.viser_port and name in self._served_names()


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
        limit = self.settings.max_body_bytes
        if scope.get("path") in self.settings.upload_paths:
            limit = self.settings.max_upload_bytes
        if not headers.get("content-length", "0").isdigit():
            await _refuse(scope, receive, send, 400, "Content-Length header is not a byte count")
            return
        body = await _read_body(headers, receive, limit)
        if body is None:
            await _refuse(scope, receive, send, 413, f"request body over {limit} bytes")
            return
        if self.settings.token is not None and query.get("token"):
            send = _with_cookie(send, self.settings.token)
        await self.app(scope, _replay(body, receive), send)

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


async def _read_body(headers: dict[str, str], receive: Receive, limit: int) -> bytes | None:
    """The whole request body, or None if it is over ``limit`` bytes (told by Content-Length or counted)."""
    if int(headers.get("content-length", "0")) > limit:
        return None
    chunks, size = [], 0
    while True:
        message = await receive()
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
