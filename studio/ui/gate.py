"""The door to the 3-D studio: viser behind the API's own address, token and Origin check.

Viser 1.1.1 has no authentication, does not check ``Origin`` and offers no hook before a websocket is
accepted. So viser listens on an internal loopback port, and the studio's public address serves it:

- no GET creates anything. ``GET /viser/`` (the Start button, or typed in the address bar) answers a small
  page whose script sends ``POST /viser/`` from the studio's own origin (the ``Origin`` header is required
  and checked); that POST creates the session, keeps the owner key in the ``studio_owner`` cookie
  (:mod:`studio.api.owners`) and gives ``/viser/s/<id>/`` (the id in the URL: a reload returns to the same
  session), which the page then replaces itself with. From another site's page (an ``<img>``, a link:
  ``Sec-Fetch-Site`` ``cross-site`` or ``same-site``) ``GET /viser/`` redirects to the landing page; an
  ``<img>`` or curl runs no script, so nothing is made. ``/viser/?session=<id>[&watch=1]`` redirects to
  ``/viser/s/<id>/`` or to the read-only ``/viser/w/<key>/``, whose key does not reveal the id
  (:meth:`studio.session.manager.SessionManager.watch_key`); these pages are viser's own ``index.html``;
- the page's websocket (``ws://<host>/viser/s/<id>``, ``.../w/<key>``: viser's client derives it from the
  page address) is relayed to viser, with a secret path prefix that tells the studio which session it shows.

Both are routes of the FastAPI app, so :class:`studio.api.security.SecurityMiddleware` checks them like any
API call: ``Host``, ``Origin`` (a page of another site is refused) and the token (the cookie set by
``/?token=...``). :func:`guard` closes, right after the handshake and before a single message, every
connection to viser's own port that does not carry the secret (when a token is set) or that comes from a
page of another origin. With a token, ``/viser/s/<id>/`` and its websocket need the session's owner key
(the cookie), and a websocket that names no session is refused.
"""

from __future__ import annotations

import asyncio
import gzip
import logging
import re
import secrets
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import viser
import websockets.asyncio.client
from fastapi import APIRouter, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import JSONResponse, RedirectResponse, Response

from studio.api.owners import is_owner, new_owner_key, owner_cookie, owner_of_key, presented_key
from studio.api.security import is_loopback
from studio.exceptions import Conflict, NotFound

PREFIX = "/viser"
"""Where the 3-D studio is served on the API's address."""
SUBPROTOCOL = f"viser-v{viser.__version__}"
_ID = re.compile(r"[A-Za-z0-9_-]{1,64}")
_log = logging.getLogger(__name__)
INDEX = Path(viser.__file__).resolve().parent / "client" / "build" / "index.html"


@cache
def _page() -> tuple[bytes, bytes]:
    raw = INDEX.read_bytes()
    return raw, gzip.compress(raw)


def connection_request(server: viser.ViserServer, client_id: int) -> tuple[str, str | None]:
    """Path and ``Origin`` header of the websocket handshake of viser client ``client_id``.

    Viser 1.1.1 (pinned exactly) keeps the raw connection in ``WebsockServer._live_connections``; there is
    no public accessor, so this one function reads it.
    """
    connection = server._websock_server._live_connections.get(client_id)  # noqa: SLF001
    if connection is None or connection.request is None:
        return "/", None
    return connection.request.path, connection.request.headers.get("Origin")


def guard(server: viser.ViserServer, secret: str, *, gated: bool) -> None:
    """Refuse viser connections not made through the gate (``gated``) or from a foreign page.

    Runs as viser's transport-level connect callback, after the handshake and before viser sends anything;
    a refused connection is closed with code 1008 (policy violation).
    """
    own_port = server.get_port()

    async def check(connection: Any) -> None:
        path, origin = connection_request(server, connection.client_id)
        through_gate = path.startswith(f"/{secret}/")
        direct_ok = not gated and (origin is None or is_loopback_origin(origin, own_port))
        if through_gate or direct_ok:
            return
        raw = server._websock_server._live_connections.get(connection.client_id)  # noqa: SLF001
        _log.warning("refused a viser connection (origin %r, gated %s)", origin, gated)
        if raw is not None:
            await raw.close(1008, "connect through the studio's own page")

    server._websock_server.on_client_connect(check)  # noqa: SLF001


def binding(path: str, secret: str) -> tuple[str | None, str]:
    """What a relayed connection's path asks for: (session id, "own") or (session id, "watch") for
    ``s/<id>[/watch]``, (watch key, "watch key") for ``w/<key>``, (None, "own") for a new session."""
    parts = [p for p in path.split("?")[0].split("/") if p]
    if parts[:1] != [secret]:
        return None, "own"
    rest = parts[1:]
    if len(rest) >= 2 and rest[0] == "s" and _ID.fullmatch(rest[1]):
        return rest[1], "watch" if rest[2:3] == ["watch"] else "own"
    if len(rest) == 2 and rest[0] == "w" and _ID.fullmatch(rest[1]):
        return rest[1], "watch key"
    return None, "own"


OWN_SITES = (None, "same-origin", "none")
"""``Sec-Fetch-Site`` values of a ``GET /viser/`` answered with the page that starts a session: the studio's
own page, the address bar, or a client that sends no fetch metadata."""
START_PAGE = b"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>RbD Studio</title></head>
<body><form method="post" action="/viser/"><p>Starting a new session&hellip;</p>
<noscript><button type="submit">Start a session</button></noscript></form>
<script>
fetch("/viser/", {method: "POST", credentials: "same-origin", headers: {accept: "application/json"}})
  .then((r) => r.ok ? r.json() : Promise.reject(r.status))
  .then((answer) => location.replace(answer.url))
  .catch((why) => { document.querySelector("p").textContent = "Could not start a session (" + why + ")."; });
</script></body></html>
"""
"""What ``GET /viser/`` answers: its script (or, without scripts, its form) POSTs ``/viser/``, which
creates the session, then replaces the page with the session's address (Back does not make another)."""


def studio_url(request: Request) -> str:
    """The 3-D studio's address for the landing page's Start button (same origin as the API; the token
    travels in its cookie, never in the address)."""
    return f"{PREFIX}/"


def _may_have(ui: Any, request: Request | WebSocket, session: str) -> bool:
    """Whether this browser may open session ``session``: anyone without a token, else its owner."""
    if ui.token is None:
        return True
    try:
        return is_owner(ui.manager, session, presented_key(request.headers, request.cookies))
    except NotFound:
        return False


def router(get_ui: Callable[[], Any]) -> APIRouter:
    """Routes of the 3-D studio, to include in the API app (inside its security middleware).

    Parameters
    ----------
    get_ui : callable
        Returns the running :class:`studio.ui.studio.StudioUI` (created in the app's lifespan).
    """
    routes = APIRouter(include_in_schema=False)

    def page(request: Request) -> Response:
        raw, zipped = _page()
        if "gzip" in request.headers.get("accept-encoding", ""):
            return Response(zipped, media_type="text/html", headers={"content-encoding": "gzip"})
        return Response(raw, media_type="text/html")

    @routes.get(PREFIX)
    @routes.get(f"{PREFIX}/")
    def start(request: Request, session: str | None = None, watch: bool = False) -> Response:
        ui = get_ui()
        if session is None:  # a new learner: the page that POSTs for a session (watching needs one)
            if request.headers.get("sec-fetch-site") not in OWN_SITES:
                return RedirectResponse("/", status_code=303)  # another site's page: go to the landing page
            return Response(START_PAGE, media_type="text/html", headers={"cache-control": "no-store"})
        try:
            ui.manager.owner(session)
        except NotFound as error:
            raise HTTPException(404, detail=str(error)) from None
        if not _may_have(ui, request, session):
            raise HTTPException(403, detail=f"session {session} belongs to another browser")
        target = f"w/{ui.manager.watch_key(session)}/" if watch else f"s/{session}/"
        return RedirectResponse(f"{PREFIX}/{target}", status_code=303)

    @routes.post(PREFIX)
    @routes.post(f"{PREFIX}/")
    def create(request: Request) -> Response:
        """A new session for this browser: ``{"url": ...}`` (201) to a script asking for JSON, else 303."""
        if request.headers.get("origin") is None:  # the middleware refuses another site's Origin
            raise HTTPException(403, detail="POST /viser/: only the studio's own page (Origin) starts one")
        key = presented_key(request.headers, request.cookies)
        fresh = key is None
        key = key or new_owner_key()
        url = f"{PREFIX}/s/{get_ui().manager.create(owner=owner_of_key(key)).id}/"
        if "application/json" in request.headers.get("accept", ""):
            response: Response = JSONResponse({"url": url}, status_code=201)
        else:
            response = RedirectResponse(url, status_code=303)
        if fresh:
            response.headers.append("set-cookie", owner_cookie(key))
        return response

    @routes.get(PREFIX + "/s/{session}/")
    @routes.get(PREFIX + "/s/{session}/watch/")
    def studio_page(request: Request, session: str) -> Response:
        ui = get_ui()
        try:
            ui.manager.get(session)
        except (NotFound, Conflict) as error:
            raise HTTPException(404 if isinstance(error, NotFound) else 409, detail=str(error)) from None
        if not _may_have(ui, request, session):
            raise HTTPException(403, detail=f"session {session} belongs to another browser")
        return page(request)

    @routes.get(PREFIX + "/w/{key}/")
    def watch_page(request: Request, key: str) -> Response:
        try:
            get_ui().manager.watched(key)
        except NotFound as error:
            raise HTTPException(404, detail=str(error)) from None
        return page(request)

    @routes.websocket(PREFIX)
    @routes.websocket(PREFIX + "/s/{session}")
    @routes.websocket(PREFIX + "/s/{session}/watch")
    @routes.websocket(PREFIX + "/w/{key}")
    async def relay(websocket: WebSocket) -> None:
        ui = get_ui()
        if SUBPROTOCOL not in websocket.scope.get("subprotocols", []):
            await websocket.close(1002, f"expected subprotocol {SUBPROTOCOL}")
            return
        tail = websocket.url.path.removeprefix(PREFIX)
        session = websocket.path_params.get("session")
        if ui.token is not None and "key" not in websocket.path_params:
            if session is None or not _may_have(ui, websocket, session):
                await websocket.close(1008, "open your own session (the studio's Start button)")
                return
        upstream_url = f"ws://127.0.0.1:{ui.server.get_port()}/{ui.secret}{tail or '/'}"
        async with websockets.asyncio.client.connect(
            upstream_url,
            subprotocols=[SUBPROTOCOL],  # type: ignore[list-item]
            max_size=None,
            compression=None,
        ) as upstream:
            await websocket.accept(subprotocol=SUBPROTOCOL)
            await _pump(websocket, upstream)

    return routes


async def _pump(websocket: WebSocket, upstream: Any) -> None:
    async def down() -> None:
        async for frame in upstream:
            if isinstance(frame, bytes):
                await websocket.send_bytes(frame)
            else:
                await websocket.send_text(frame)

    async def up() -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            await upstream.send(message.get("bytes") or message.get("text") or b"")

    tasks = [asyncio.create_task(down()), asyncio.create_task(up())]
    try:
        await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    except (WebSocketDisconnect, websockets.exceptions.ConnectionClosed):
        pass
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        await upstream.close()
        try:
            await websocket.close()
        except (RuntimeError, WebSocketDisconnect):  # Already closed by the browser.
            pass


def new_secret() -> str:
    """A fresh path secret for the gate's relayed connections."""
    return secrets.token_urlsafe(18)


def is_loopback_origin(origin: str, port: int) -> bool:
    """Whether ``origin`` is viser's own page: http on a loopback address and viser's ``port``."""
    parts = urlsplit(origin)
    try:
        return parts.scheme in ("http", "https") and parts.port == port and is_loopback(parts.hostname or "")
    except ValueError:
        return False
