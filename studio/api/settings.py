"""Settings of ``studio serve`` (address, sessions folder, token, caps, timeouts), validated on construction,
and the host names they serve."""

from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

from studio.exceptions import InvalidInput
from studio.session.manager import default_root

_WILDCARD_HOSTS = ("0.0.0.0", "::", "")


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
    body_timeout : float, default 30
        Longest wait for the next part of a request body [s] (408 after it).
    header_timeout : float, default 10
        Longest wait for a request's headers once it has begun [s] (the connection is closed after it;
        :mod:`studio.serve` applies it).
    admin_token : str or None
        The administrator's own credential for ``/api/admin/`` (``X-Admin-Token``; at least 16 characters,
        not the ``token`` every student holds). None: no admin view.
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
    body_timeout: float = 30.0
    header_timeout: float = 10.0
    admin_token: str | None = field(default=None, repr=False)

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
        if self.admin_token is not None and (
            not isinstance(self.admin_token, str)
            or not re.fullmatch(r"\S{16,}", self.admin_token)
            or self.admin_token == self.token
        ):
            raise InvalidInput(
                "admin_token ($STUDIO_ADMIN_TOKEN) must be at least 16 characters without spaces, "
                "and not the token the students hold",
                field="admin_token",
            )
        for name in ("body_timeout", "header_timeout"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0.1 <= value <= 3600:
                raise InvalidInput(
                    f"{name} must be a number of seconds in [0.1, 3600], got {value!r}", field=name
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
