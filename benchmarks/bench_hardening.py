"""Figures of issue 12 (a studio a classroom can leave running): start-up with 1,000 sessions on disk,
threads and memory over 100 recording downloads, and read latency while one session auto-demonstrates.

Prints, each against its target:

1. ``startup``: a ``SessionManager`` opened on a folder of 1,000 sessions (each with a demonstration and a
   model), in a fresh process: seconds, threads of the process (the kernel's count, Rerun's native threads
   included), RSS, and the first listing's time (targets: < 5 s, < 100 threads, < 600 MB).
2. ``downloads``: 100 ``GET .../recording.rrd`` of one recorded session through the real app: threads and
   RSS before and after (targets: threads back to baseline +-2, RSS growth < 50 MB).
3. ``reads``: a real ``studio serve`` on 127.0.0.1; one client auto-demonstrates 50 demonstrations in one
   session while 50 client threads read the listing and another session (p50/p95; target p95 < 100 ms).

Bounded: every part stops after ``--seconds`` (default 60) and the sessions live in a temporary folder.

    .venv/bin/python benchmarks/bench_hardening.py [--sessions 1000] [--seconds 60] [--part all]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import shutil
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


def part_reads(clients: int, seconds: float, count: int = 50) -> None:
    folder = Path(tempfile.mkdtemp(prefix="bench-hardening-"))
    server, base = start_server(folder)
    try:
        with httpx.Client(base_url=base, timeout=120) as http:
            busy = http.post("/api/sessions", json={}).json()["id"]
            other = http.post("/api/sessions", json={}).json()["id"]
        finished = threading.Event()
        latencies: list[float] = []
        lock = threading.Lock()
        auto: dict[str, float] = {}

        def demonstrate() -> None:
            started = time.perf_counter()
            with httpx.Client(base_url=base, timeout=seconds + 60) as http:
                if count:
                    http.post(f"/api/sessions/{busy}/demonstrations/auto", json={"count": count, "seed": 1})
                else:  # the baseline: the same reads with no command running, for 10 s
                    time.sleep(10)
            auto["seconds"] = time.perf_counter() - started
            finished.set()

        def read() -> None:
            mine: list[float] = []
            with httpx.Client(base_url=base, timeout=60) as http:
                while not finished.is_set() and len(mine) < 2000:
                    for url in ("/api/sessions", f"/api/sessions/{other}", f"/api/sessions/{busy}"):
                        started = time.perf_counter()
                        http.get(url).raise_for_status()
                        mine.append(time.perf_counter() - started)
            with lock:
                latencies.extend(mine)

        workers = [threading.Thread(target=read) for _ in range(clients)]
        writer = threading.Thread(target=demonstrate)
        writer.start()
        for worker in workers:
            worker.start()
        finished.wait(seconds)
        finished.set()
        for thread in (*workers, writer):
            thread.join(seconds + 60)
        ms = np.array(latencies) * 1000
        print(
            f"reads: {len(ms)} reads by {clients} clients while {count} demonstrations were made "
            f"({auto.get('seconds', float('nan')):.1f} s): p50 {np.percentile(ms, 50):.1f} ms, "
            f"p95 {np.percentile(ms, 95):.1f} ms (target < 100 ms), max {ms.max():.0f} ms"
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
    args = parser.parse_args()
    print(f"load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.part in ("all", "startup"):
        part_startup(args.sessions, args.seconds)
    if args.part in ("all", "downloads"):
        part_downloads(args.downloads, args.seconds)
    if args.part in ("all", "reads"):
        part_reads(args.clients, args.seconds, args.auto)


if __name__ == "__main__":
    main()
