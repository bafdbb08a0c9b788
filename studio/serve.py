"""``studio serve`` (the HTTP API on uvicorn) and ``studio replay`` (open a session's Rerun recording).

The studio listens on 127.0.0.1 by default; another ``--host`` prints a warning and requires a token,
given as ``--token`` or, kept out of the process list, in ``$STUDIO_TOKEN``
(:class:`~studio.api.security.Settings` refuses it otherwise); the administrator's own credential comes
from ``$STUDIO_ADMIN_TOKEN`` (or ``--admin-token``). One server per sessions folder: a second
``studio serve`` on the same folder says which process holds it and exits with status 2. A request whose
headers do not all arrive within ``header_timeout`` seconds is dropped (uvicorn has no such limit). Once
the server answers, a background thread loads numba's compiled kernels (:func:`warm_kernels`).
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from studio.api.security import Settings
from studio.exceptions import StudioError
from studio.heap import cap_malloc_arenas, fix_mmap_threshold
from studio.lazy_imports import HEAVY
from studio.session.manager import default_root, folder_lock, recording_file

WARM_DELAY = 0.5
"""Seconds between the server's start and the warm-up of the compiled kernels (the first request first)."""
_log = logging.getLogger(__name__)


def add_serve_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add ``--port --viser-port --sessions --host --token --admin-token``; ``serve`` handles the parser."""
    parser.add_argument("--port", type=int, default=8000, help="port of the API (default 8000; 0 = free)")
    parser.add_argument(
        "--viser-port",
        type=int,
        default=8080,
        help="loopback port of the 3-D studio's viser server (default 8080; browsers reach it through the "
        "studio's own address, behind the same checks)",
    )
    parser.add_argument(
        "--sessions",
        type=Path,
        default=None,
        help="sessions directory (default $STUDIO_SESSIONS or ./sessions)",
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument(
        "--token",
        default=None,
        help="bearer token every request must carry (default $STUDIO_TOKEN, which keeps it out of ps)",
    )
    parser.add_argument(
        "--admin-token",
        default=None,
        help="the administrator's credential for /admin and /api/admin/ (default $STUDIO_ADMIN_TOKEN, "
        "which keeps it out of ps; not the students' --token)",
    )
    parser.add_argument(
        "--access-log", action="store_true", help="print one line per HTTP request (uvicorn's access log)"
    )
    parser.set_defaults(handler=serve_command)
    return parser


def add_replay_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add ``ID`` and ``--sessions`` and make ``replay`` the parser's handler."""
    parser.add_argument("session_id", metavar="ID", help="the session whose recording to open")
    parser.add_argument("--sessions", type=Path, default=None, help="sessions directory")
    parser.set_defaults(handler=replay_command)
    return parser


def settings_from_args(args: argparse.Namespace) -> Settings:
    """:class:`Settings` from the parsed ``serve`` arguments (validated)."""
    return Settings(
        host=args.host,
        port=args.port,
        viser_port=args.viser_port,
        sessions=args.sessions if args.sessions is not None else default_root(),
        token=args.token if args.token is not None else os.environ.get("STUDIO_TOKEN") or None,
        admin_token=args.admin_token or os.environ.get("STUDIO_ADMIN_TOKEN") or None,
    )


def address(settings: Settings, port: int | None = None) -> str:
    """The address to open in a browser (with the token, which sets the cookie)."""
    host = settings.host if settings.host not in ("0.0.0.0", "::", "") else "127.0.0.1"
    host = f"[{host}]" if ":" in host else host
    query = f"?token={settings.token}" if settings.token else ""
    return f"http://{host}:{settings.port if port is None else port}/{query}"


def listening_socket(settings: Settings) -> socket.socket:
    """The bound TCP socket uvicorn serves on (``settings.port`` 0 picks a free port)."""
    family = socket.AF_INET6 if ":" in settings.host else socket.AF_INET
    # IPPROTO_TCP, not the default 0: asyncio sets TCP_NODELAY on accepted connections only for sockets
    # whose proto is TCP; without it Nagle + the client's delayed ACK hold each keep-alive response ~40 ms.
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((settings.host, settings.port))
    return sock


def header_timeout_protocol(timeout: float) -> type:
    """uvicorn's HTTP protocol, closing a connection whose request headers take over ``timeout`` seconds
    (counted from the request's first byte; an idle keep-alive connection is uvicorn's to close).

    Built on uvicorn's httptools protocol (the C parser: about a third less CPU per request than h11's pure
    Python one) when ``httptools`` is installed, else on h11's.
    """
    try:
        import uvicorn.protocols.http.httptools_impl as httptools_impl

        base: type = httptools_impl.HttpToolsProtocol
    except ImportError:
        import uvicorn.protocols.http.h11_impl as h11_impl

        base = h11_impl.H11Protocol

    class HeaderTimeoutProtocol(base):  # type: ignore[misc, valid-type]
        _header_timer: asyncio.TimerHandle | None = None

        def data_received(self, data: bytes) -> None:
            between = self.cycle is None or self.cycle.response_complete
            if between and self._header_timer is None:
                self._header_timer = self.loop.call_later(timeout, self._headers_late)
            super().data_received(data)

        def handle_events(self) -> None:  # h11: the headers are in once a new cycle exists
            cycle = self.cycle
            super().handle_events()
            if self.cycle is not cycle:
                self._headers_in()

        def on_headers_complete(self) -> None:  # httptools' parser callback
            super().on_headers_complete()
            self._headers_in()

        def _headers_in(self) -> None:
            if self._header_timer is not None:
                self._header_timer.cancel()
                self._header_timer = None

        def _headers_late(self) -> None:
            self._header_timer = None
            if (self.cycle is None or self.cycle.response_complete) and not self.transport.is_closing():
                self.transport.close()

        def connection_lost(self, exc: Exception | None) -> None:
            self._headers_in()
            super().connection_lost(exc)

    return HeaderTimeoutProtocol


def serve(settings: Settings, *, log_level: str = "warning", access_log: bool = False) -> None:
    """Run the API on uvicorn until interrupted; print the address to open (and a warning off loopback).

    ``log_level`` is uvicorn's ("debug" ... "critical"); ``access_log`` prints a line per request. Raises
    :class:`~studio.exceptions.Conflict` (naming the process) if another server holds the folder.
    """
    import uvicorn

    from studio.api.app import create_app

    cap_malloc_arenas()
    fix_mmap_threshold()
    lock = folder_lock(settings.sessions)
    warning = settings.exposure_warning()
    if warning is not None:
        print(warning, file=sys.stderr)
    sock = listening_socket(settings)
    port = sock.getsockname()[1]
    home = address(settings, port)
    print(f"RbD Studio: open {home}", flush=True)
    print(
        f"  3-D studio: {home.split('?')[0]}viser/ (each browser gets its own session; add "
        "?session=ID&watch=1 to follow one read-only)",
        flush=True,
    )
    config = uvicorn.Config(
        create_app(settings, lock_folder=False),
        host=settings.host,
        port=port,
        log_level=log_level,
        access_log=access_log,
        http=header_timeout_protocol(settings.header_timeout),
        timeout_keep_alive=5,
    )
    server = uvicorn.Server(config)
    threading.Thread(target=warm_kernels, args=(server,), name="warm-kernels", daemon=True).start()
    try:
        server.run(sockets=[sock])
    finally:
        lock.release()


def warm_kernels(server: object | None = None) -> float:
    """Load numba's compiled kernels (the DS step loop, the collision sweep, DTW) from its disk cache, or
    compile them, on tiny inputs, so that the first rollout does not pay the 1-2 s: :data:`WARM_DELAY`
    after ``server`` (a ``uvicorn.Server``) has started. A failure is logged, never raised. Returns the
    seconds the warm-up took."""
    while server is not None and not getattr(server, "started", True):
        if getattr(server, "should_exit", False):
            return 0.0
        time.sleep(0.05)
    time.sleep(WARM_DELAY if server is not None else 0.0)
    begin = time.perf_counter()
    try:
        import numpy as np

        with HEAVY:  # not beside a request's own first imports (:mod:`studio.lazy_imports`)
            import scipy.spatial.transform  # noqa: F401  (the recorder's and the replay's rotations)

            from studio.learn.align import dtw_path
            from studio.learn.dynamics import ModulatedDS
            from studio.sim.arm_collision import ArmCollision
            from studio.sim.world import World
            from studio.tasks.box import default_scene

        lower, upper = -np.ones(2), np.ones(2)
        ds = ModulatedDS(np.zeros((3, 1, 2)), 0.01, lower=lower, upper=upper)
        ds.run(ds.initial_state(np.zeros((1, 2))), np.full(2, 0.5), 4)
        world = World("hoap3", "right", default_scene("hoap3", "right"))
        ArmCollision(world).sweep(np.tile(world.arm.rest, (2, 1)), np.ones(2, bool))
        dtw_path(np.zeros((3, 2)), np.ones((4, 2)))
    except Exception:
        _log.exception("warming the compiled kernels failed; they compile on first use")
    return time.perf_counter() - begin


def serve_command(args: argparse.Namespace) -> int:
    """``studio serve``."""
    level = getattr(args, "log_level", "warning")
    serve(settings_from_args(args), log_level=level, access_log=bool(getattr(args, "access_log", False)))
    return 0


def _viewer_can_run() -> bool:
    return sys.platform in ("darwin", "win32") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


def replay(session_id: str, sessions_dir: Path | None = None) -> int:
    """Open the session's recording in the Rerun viewer, or print the command that opens it."""
    path = recording_file(session_id, sessions_dir)
    if not path.is_file():
        raise StudioError(f"session {session_id} has no recording at {path} (was recording off?)")
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if Path(rerun).is_file() and _viewer_can_run():
        return subprocess.run([rerun, str(path)], check=False).returncode
    print(f"no display for the Rerun viewer here; open the recording with:\n  rerun {path}")
    return 0


def replay_command(args: argparse.Namespace) -> int:
    """``studio replay ID``."""
    return replay(args.session_id, args.sessions)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m studio.serve [options]`` (what ``studio serve`` runs)."""
    parser = add_serve_arguments(argparse.ArgumentParser(prog="studio serve"))
    try:
        return serve_command(parser.parse_args(argv))
    except StudioError as error:
        print(f"studio serve: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
