"""Figures of issue 12 (a studio a classroom can leave running): start-up with 1,000 sessions on disk,
threads and memory over 100 recording downloads, and read latency while one session auto-demonstrates.

Prints, each against its target:

1. ``startup``: a ``SessionManager`` opened on a folder of 1,000 sessions (each with a demonstration and a
   model), in a fresh process: seconds, threads of the process (the kernel's count, Rerun's native threads
   included), RSS, and the first listing's time (targets: < 5 s, < 100 threads, < 600 MB).
2. ``downloads``: 100 ``GET .../recording.rrd`` of one recorded session through the real app: threads and
   RSS before and after (targets: threads back to baseline +-2, RSS growth < 50 MB).
3. ``reads``: a real ``studio serve`` on 127.0.0.1; one client auto-demonstrates 50 demonstrations in one
   session while 50 client threads read the listing, that session and another (p50/p95; target p95 < 100
   ms), after the floor: the same reads for 10 s with no command. ``--client lean`` (default) sends them on
   raw keep-alive sockets, ``--client httpx`` through httpx, whose own cost the earlier figures included.

Bounded: every part stops after ``--seconds`` (default 60) and the sessions live in a temporary folder.

    .venv/bin/python benchmarks/bench_hardening.py [--sessions 1000] [--seconds 60] [--part all]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def os_threads() -> int:
    return len(os.listdir("/proc/self/task"))


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        return int(next(x for x in f if x.startswith("VmRSS:")).split()[1]) / 1024


def make_folder(root: Path, count: int) -> None:
    """``count`` sessions: one made by the studio (two demonstrations, a model), copied with fresh ids."""
    from studio.session.manager import SessionManager

    manager = SessionManager(root, recording=False)
    session = manager.create()
    session.auto_demonstrate(2, seed=1)
    session.train(components=1)
    manager.close()
    source = root / session.id
    for k in range(count - 1):
        new_id = f"{k:012x}"
        target = root / new_id
        shutil.copytree(source, target)
        meta = json.loads((target / "session.json").read_text())
        (target / "session.json").write_text(json.dumps({**meta, "id": new_id}))


STARTUP = """
import json, os, sys, time
sys.path.insert(0, {root!r})
from studio.session.manager import SessionManager
started = time.perf_counter()
manager = SessionManager({folder!r}, recording=True)
opened = time.perf_counter() - started
started = time.perf_counter()
listing = manager.list()
listed = time.perf_counter() - started
with open("/proc/self/status") as f:
    rss = int(next(x for x in f if x.startswith("VmRSS:")).split()[1]) / 1024
threads, fds = len(os.listdir("/proc/self/task")), len(os.listdir("/proc/self/fd"))
print(json.dumps({{"seconds": opened, "list_seconds": listed, "sessions": len(listing),
                   "threads": threads, "rss_mb": rss, "fds": fds}}))
"""


def part_startup(count: int, seconds: float) -> None:
    folder = Path(tempfile.mkdtemp(prefix="bench-hardening-"))
    try:
        started = time.perf_counter()
        make_folder(folder, count)
        print(f"startup: built {count} sessions in {time.perf_counter() - started:.1f} s")
        out = subprocess.run(
            [sys.executable, "-c", STARTUP.format(root=str(ROOT), folder=str(folder))],
            capture_output=True, text=True, timeout=seconds, check=True,
        )  # fmt: skip
        figures = json.loads(out.stdout.strip().splitlines()[-1])
        print(
            f"startup: {figures['sessions']} sessions opened in {figures['seconds']:.2f} s (target < 5 s), "
            f"{figures['threads']} threads (< 100), {figures['rss_mb']:.0f} MB RSS (< 600), "
            f"{figures['fds']} fds; first listing {figures['list_seconds'] * 1000:.0f} ms"
        )
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def part_downloads(count: int, seconds: float) -> None:
    from studio.api.app import create_app
    from studio.api.security import Settings

    folder = Path(tempfile.mkdtemp(prefix="bench-hardening-"))
    loop = asyncio.new_event_loop()
    app = create_app(Settings(sessions=folder, viser_port=0), recording=True)
    lifespan = app.router.lifespan_context(app)
    loop.run_until_complete(lifespan.__aenter__())
    client = httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://127.0.0.1:8000")

    def call(method: str, url: str, **kwargs: object) -> httpx.Response:
        return loop.run_until_complete(client.request(method, url, **kwargs))  # type: ignore[arg-type]

    try:
        sid = call("POST", "/api/sessions", json={}).json()["id"]
        call("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 2}, timeout=120)
        call("GET", f"/api/sessions/{sid}/recording.rrd", timeout=60)  # what is built once per process
        threads, rss = os_threads(), rss_mb()
        started, done, size = time.perf_counter(), 0, 0
        while done < count and time.perf_counter() - started < seconds:
            response = call("GET", f"/api/sessions/{sid}/recording.rrd", timeout=60)
            assert response.status_code == 200, response.text
            done, size = done + 1, len(response.content)
        elapsed = time.perf_counter() - started
        print(
            f"downloads: {done} x {size / 1024:.0f} KiB in {elapsed:.1f} s; threads {threads} -> "
            f"{os_threads()} (target +-2), RSS {rss:.0f} -> {rss_mb():.0f} MB (target growth < 50 MB)"
        )
    finally:
        loop.run_until_complete(client.aclose())
        loop.run_until_complete(lifespan.__aexit__(None, None, None))
        loop.close()
        shutil.rmtree(folder, ignore_errors=True)


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "off"}
    command = [
        sys.executable,
        "-m",
        "studio.serve",
        "--sessions",
        str(folder),
        "--port",
        "0",
        "--viser-port",
        "0",
    ]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    line = server.stdout.readline() if server.stdout else ""
    if "open " not in line:
        server.kill()
        raise RuntimeError(f"studio serve did not start: {line!r}")
    base = line.split("open ")[1].strip().rstrip("/")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # the socket is bound before uvicorn listens on it
        try:
            if httpx.get(f"{base}/api/health", timeout=5).status_code == 200:
                return server, base
        except httpx.TransportError:
            time.sleep(0.1)
    server.kill()
    raise RuntimeError("studio serve did not answer /api/health within 60 s")


class LeanClient:
    """GETs on one keep-alive HTTP/1.1 connection with no client library, so that the reads time the server:
    httpx costs about 1.3 ms of the client's CPU per request, more than the server's 0.5 ms (2 cores), and 50
    httpx threads in one process time their own GIL."""

    def __init__(self, base: str) -> None:
        address = httpx.URL(base)
        self.host = f"{address.host}:{address.port}"
        self.sock = socket.create_connection((address.host, address.port), timeout=60)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.file = self.sock.makefile("rb")

    def get(self, path: str) -> int:
        """The status of ``GET path`` (its body read and dropped)."""
        self.sock.sendall(f"GET {path} HTTP/1.1\r\nHost: {self.host}\r\n\r\n".encode())
        status, length = int(self.file.readline().split()[1]), 0
        while (line := self.file.readline()) not in (b"\r\n", b""):
            name, _, value = line.partition(b":")
            if name.strip().lower() == b"content-length":
                length = int(value)
        self.file.read(length)
        return status

    def close(self) -> None:
        self.file.close()
        self.sock.close()


class HttpxClient:
    """The same GETs through httpx (what the figures before the lean client were measured with)."""

    def __init__(self, base: str) -> None:
        self.http = httpx.Client(base_url=base, timeout=60)

    def get(self, path: str) -> int:
        return self.http.get(path).status_code

    def close(self) -> None:
        self.http.close()


def read_phase(
    base: str, urls: list[str], clients: int, client: type, seconds: float, command: object
) -> str:
    """``clients`` threads read ``urls`` in turn while ``command()`` runs (or for ``seconds`` when it is
    None); the latencies' p50/p95/max and the command's time."""
    finished, lock, latencies, took = threading.Event(), threading.Lock(), [], {}

    def run_command() -> None:
        started = time.perf_counter()
        if callable(command):
            command()
        else:
            finished.wait(seconds)
        took["seconds"] = time.perf_counter() - started
        finished.set()

    def read() -> None:
        mine: list[float] = []
        connection = client(base)
        try:
            while not finished.is_set():
                for url in urls:
                    started = time.perf_counter()
                    assert connection.get(url) == 200, url
                    mine.append(time.perf_counter() - started)
        finally:
            connection.close()
        with lock:
            latencies.extend(mine)

    workers = [threading.Thread(target=read) for _ in range(clients)]
    writer = threading.Thread(target=run_command)
    load = os.getloadavg()[0]
    writer.start()
    for worker in workers:
        worker.start()
    finished.wait(seconds + 600)
    finished.set()
    for thread in (*workers, writer):
        thread.join(seconds + 60)
    ms = np.array(latencies) * 1000
    return (
        f"{len(ms)} reads by {clients} clients in {took.get('seconds', float('nan')):.1f} s: "
        f"p50 {np.percentile(ms, 50):.1f} ms, p95 {np.percentile(ms, 95):.1f} ms, max {ms.max():.0f} ms "
        f"(load {load:.1f}-{os.getloadavg()[0]:.1f})"
    )


def part_reads(clients: int, seconds: float, count: int = 50, client: str = "lean") -> None:
    folder = Path(tempfile.mkdtemp(prefix="bench-hardening-"))
    server, base = start_server(folder)
    kind = {"lean": LeanClient, "httpx": HttpxClient}[client]
    try:
        with httpx.Client(base_url=base, timeout=120) as http:
            busy = http.post("/api/sessions", json={}).json()["id"]
            other = http.post("/api/sessions", json={}).json()["id"]
            warm = http.post("/api/sessions", json={}).json()["id"]  # numba's kernels, the teacher: loaded
            http.post(f"/api/sessions/{warm}/demonstrations/auto", json={"count": 1}).raise_for_status()
            http.delete(f"/api/sessions/{warm}").raise_for_status()
        urls = ["/api/sessions", f"/api/sessions/{other}", f"/api/sessions/{busy}"]

        def demonstrate() -> None:
            with httpx.Client(base_url=base, timeout=seconds + 600) as http:
                auto = {"count": count, "seed": 1}
                http.post(f"/api/sessions/{busy}/demonstrations/auto", json=auto).raise_for_status()

        floor = read_phase(base, urls, clients, kind, min(seconds, 10.0), None)
        print(f"reads ({client} client), floor, no command: {floor}", flush=True)
        loaded = read_phase(base, urls, clients, kind, seconds, demonstrate if count else None)
        print(
            f"reads ({client} client), while {count} demonstrations were made: {loaded} (target p95 < 100 ms)"
        )
    finally:
        server.terminate()
        server.wait(60)
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sessions", type=int, default=1000)
    parser.add_argument("--downloads", type=int, default=100)
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--auto", type=int, default=50, help="demonstrations made during the reads (0: none)")
    parser.add_argument("--part", choices=("all", "startup", "downloads", "reads"), default="all")
    parser.add_argument("--client", choices=("lean", "httpx"), default="lean", help="how the reads are sent")
    args = parser.parse_args()
    print(f"load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.part in ("all", "startup"):
        part_startup(args.sessions, args.seconds)
    if args.part in ("all", "downloads"):
        part_downloads(args.downloads, args.seconds)
    if args.part in ("all", "reads"):
        part_reads(args.clients, args.seconds, args.auto, args.client)


if __name__ == "__main__":
    main()
