"""Start-up of ``studio serve``: process start to the first answered ``GET /api/health``, beside its floor.

Each run starts ``python -m studio.cli serve`` on a free port with an empty sessions folder and polls
``/api/health`` every 5 ms until it answers 200; the floor is the same wait for a bare uvicorn app (one
Starlette route answering ``/api/health``, no studio code). Target: < 1.5 s. The median of ``--runs`` is
printed (a start-up on a loaded 2-core machine varies by seconds); the load average tells how loaded.

Bounded: ``--runs`` (default 3) starts of each, 30 s each at most; loopback only.

    .venv/bin/python benchmarks/bench_startup.py [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HOST = "127.0.0.1"
FLOOR_APP = """
import sys, uvicorn
from starlette.applications import Starlette
from starlette.responses import JSONResponse
from starlette.routing import Route
async def health(request):
    return JSONResponse({"status": "ok"})
uvicorn.run(Starlette(routes=[Route("/api/health", health)]), host="127.0.0.1", port=int(sys.argv[1]),
            log_level="warning")
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def answered(port: int) -> bool:
    """Whether ``GET /api/health`` on ``port`` answers 200 now (a raw socket: no client library's cost)."""
    try:
        with socket.create_connection((HOST, port), timeout=1) as s:
            request = f"GET /api/health HTTP/1.1\r\nHost: {HOST}:{port}\r\nConnection: close\r\n\r\n"
            s.sendall(request.encode())
            return s.recv(64).startswith(b"HTTP/1.1 200")
    except OSError:
        return False


def time_to_first_answer(command: list[str], port: int) -> float:
    """Seconds from starting ``command`` to its first 200 on ``/api/health``; the process is then stopped."""
    begin = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        while time.perf_counter() - begin < 30:
            if answered(port):
                return time.perf_counter() - begin
            if process.poll() is not None:
                raise SystemExit(f"{command} exited: {process.stderr.read().decode()[-2000:]}")
            time.sleep(0.005)
        raise SystemExit(f"{command} did not answer within 30 s")
    finally:
        process.terminate()
        process.wait(30)


def studio_start(directory: Path) -> float:
    port = free_port()
    sessions = Path(tempfile.mkdtemp(dir=directory))
    command = [sys.executable, "-m", "studio.cli", "serve", "--port", str(port)]
    command += ["--viser-port", str(free_port()), "--sessions", str(sessions)]
    return time_to_first_answer(command, port)


def floor_start() -> float:
    port = free_port()
    return time_to_first_answer([sys.executable, "-c", FLOOR_APP, str(port)], port)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (1 min)")
    with tempfile.TemporaryDirectory() as directory:
        studio, floor = [], []
        for _ in range(args.runs):
            studio.append(studio_start(Path(directory)))
            floor.append(floor_start())
    ours, bare = statistics.median(studio), statistics.median(floor)
    print(
        f"studio serve to the first /api/health: {ours:.2f} s median of {args.runs} "
        f"({', '.join(f'{s:.2f}' for s in studio)}; target < 1.5 s)"
    )
    print(
        f"floor, a bare uvicorn app on the same route: {bare:.2f} s "
        f"({', '.join(f'{s:.2f}' for s in floor)}); ratio {ours / bare:.1f}x"
    )


if __name__ == "__main__":
    main()
