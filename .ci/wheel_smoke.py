"""Smoke test of an installed rbd-studio, run by its own venv's python from a folder outside the checkout.

``python wheel_smoke.py T0`` (T0: the epoch second when ``pip install`` started) checks ``studio robots``,
``python -m studio --version``, then starts ``studio serve`` on free ports and fetches ``/``, ``/lesson``,
``/viser/`` (the 3-D page), ``/api/health`` and a session round trip (POST /api/sessions, GET it back).
Prints the seconds from T0 to the first page served. Exits non-zero on the first failure.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def fetch(url: str, body: dict | None = None) -> tuple[int, bytes]:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=60) as answer:
            return answer.status, answer.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def check(condition: bool, what: str) -> None:
    print(("ok   " if condition else "FAIL ") + what, flush=True)
    if not condition:
        sys.exit(1)


def main(t0: float) -> None:
    import studio

    check("site-packages" in studio.__file__, f"studio imported from the installation ({studio.__file__})")
    robots = subprocess.run([BIN / "studio", "robots"], capture_output=True, text=True, timeout=300)
    check(robots.returncode == 0 and "hoap3:" in robots.stdout, "studio robots " + robots.stderr[-2000:])
    version = subprocess.run([sys.executable, "-m", "studio", "--version"], capture_output=True, text=True)
    answer = version.stdout.strip()
    check(answer == f"studio {studio.__version__}", f"python -m studio --version: {answer}")
    port, viser_port = free_port(), free_port()
    base = f"http://127.0.0.1:{port}"
    with tempfile.TemporaryDirectory() as sessions:
        command = ["serve", "--port", str(port), "--viser-port", str(viser_port), "--sessions", sessions]
        server = subprocess.Popen([BIN / "studio", *command], stdout=subprocess.DEVNULL)
        try:
            deadline, status = time.monotonic() + 180, 0
            while time.monotonic() < deadline and server.poll() is None:
                try:
                    status, page = fetch(base + "/")
                    break
                except (urllib.error.URLError, ConnectionError):
                    time.sleep(0.2)
            first_page = time.time() - t0
            check(status == 200 and b"<html" in page.lower(), "GET / (the landing page)")
            status, page = fetch(base + "/lesson")
            check(status == 200 and b"<html" in page.lower(), "GET /lesson")
            status, page = fetch(base + "/viser/")
            check(status == 200 and b"<html" in page.lower(), "GET /viser/ (the 3-D studio)")
            status, page = fetch(base + "/api/health")
            check(status == 200 and json.loads(page)["status"] == "ok", f"GET /api/health: {page[:300]!r}")
            status, page = fetch(base + "/api/sessions", {"robot": "hoap3", "arm": "right", "task": "box"})
            check(status in (200, 201), f"POST /api/sessions: {status} {page[:300]!r}")
            session = json.loads(page)
            status, page = fetch(f"{base}/api/sessions/{session['id']}")
            check(status == 200 and json.loads(page)["robot"] == "hoap3", f"GET the session back: {status}")
        finally:
            server.terminate()
            server.wait(timeout=60)
    print(f"time from pip install to the first page: {first_page:.1f} s", flush=True)


if __name__ == "__main__":
    main(float(sys.argv[1]))
