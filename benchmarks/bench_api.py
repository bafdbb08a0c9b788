"""Load figures of the HTTP API against a real ``studio serve`` (uvicorn) on 127.0.0.1.

Prints: the server's start-up time (process start to the first ``/api/health`` answer; target < 3 s), the
p50/p95 latency of non-learning endpoints with one client alone (the cost of a request without
contention: a trivial endpoint answers in about 1 ms) and with 10 sessions driven concurrently (target p95 <
50 ms), and an auto-demonstrate + train + reproduce round trip of the box task (target < 5 s). The clients run
as threads of this process, on the same cores as the server; the load average printed first tells whether
other work shared them.

The floor: a bare FastAPI app on the same uvicorn settings (h11, one process) answering ``/api/health``,
loaded by the same 10 clients in the same run beside the studio's ``/api/health``; the ratio of the two
rates is what the studio's own request path (security middleware, routing, encoding) costs.

Bounded: ``--seconds`` of load (default 10), ``--requests`` per client at most (default 300); loopback only.

    .venv/bin/python benchmarks/bench_api.py [--seconds 10] [--clients 10]
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

HOST = "127.0.0.1"


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def start_server(sessions: Path, port: int) -> tuple[subprocess.Popen, float]:
    """Start ``python -m studio.serve``; return it and the seconds until /api/health answered."""
    begin = time.perf_counter()
    command = [sys.executable, "-m", "studio.serve", "--port", str(port), "--sessions", str(sessions)]
    server = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    while time.perf_counter() - begin < 30:
        try:
            if httpx.get(f"http://{HOST}:{port}/api/health", timeout=1).status_code == 200:
                return server, time.perf_counter() - begin
        except httpx.TransportError:
            time.sleep(0.01)
    server.kill()
    raise SystemExit(f"server did not start: {server.stderr.read().decode()[-2000:]}")


FLOOR_APP = """
import sys, uvicorn
from fastapi import FastAPI
app = FastAPI()
@app.get("/api/health")
def health():
    return {"status": "ok", "version": "0.1.0"}
uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]), log_level="warning", timeout_keep_alive=5)
"""


def start_floor(port: int) -> subprocess.Popen:
    """The bare FastAPI app of the floor, answering ``/api/health`` on ``port``."""
    server = subprocess.Popen([sys.executable, "-c", FLOOR_APP, str(port)], stderr=subprocess.PIPE)
    for _ in range(600):
        try:
            if httpx.get(f"http://{HOST}:{port}/api/health", timeout=1).status_code == 200:
                return server
        except httpx.HTTPError:
            time.sleep(0.05)
    server.kill()
    raise SystemExit(f"floor app did not start: {server.stderr.read().decode()[-2000:]}")


def health_load(base: str, clients: int, seconds: float, requests: int) -> tuple[float, float]:
    """``clients`` threads asking ``GET /api/health`` for ``seconds``: (requests/s, p95 [ms])."""
    latencies: list[list[float]] = [[] for _ in range(clients)]

    def one(out: list[float]) -> None:
        with httpx.Client(base_url=base, timeout=30) as c:
            end = time.perf_counter() + seconds
            for _ in range(requests):
                if time.perf_counter() > end:
                    break
                begin = time.perf_counter()
                assert c.get("/api/health").status_code == 200
                out.append(time.perf_counter() - begin)

    threads = [threading.Thread(target=one, args=(out,)) for out in latencies]
    begin = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    every = np.concatenate([np.array(out) for out in latencies])
    return len(every) / (time.perf_counter() - begin), float(np.percentile(every, 95) * 1000)


def client_load(base: str, session: str, seconds: float, requests: int, out: dict[str, list[float]]) -> None:
    """One client: reads and scene edits of its own session, in a fixed rotation."""
    with httpx.Client(base_url=base, timeout=30) as c:
        box = c.get(f"/api/sessions/{session}/scene").json()["objects"][0]
        calls = [
            ("GET /api/health", lambda: c.get("/api/health")),
            ("GET /api/sessions/{id}", lambda: c.get(f"/api/sessions/{session}")),
            ("GET .../scene", lambda: c.get(f"/api/sessions/{session}/scene")),
            ("PUT .../scene", lambda: c.put(f"/api/sessions/{session}/scene", json={"objects": [box]})),
            ("GET .../demonstrations", lambda: c.get(f"/api/sessions/{session}/demonstrations")),
            ("GET /api/robots", lambda: c.get("/api/robots")),
            ("GET .../relearning", lambda: c.get(f"/api/sessions/{session}/relearning")),
        ]
        end = time.perf_counter() + seconds
        for i in range(requests):
            if time.perf_counter() > end:
                break
            name, call = calls[i % len(calls)]
            begin = time.perf_counter()
            response = call()
            out.setdefault(name, []).append(time.perf_counter() - begin)
            assert response.status_code == 200, response.text


def moving_scene(base: str, session: str, count: int = 40) -> tuple[float, float]:
    """``PUT .../scene`` moving the box by 1 cm each time (every call writes session.json and the
    recording), one client alone: (p50, p95) [ms]. The rotation's PUT sends the scene as it is, which
    writes nothing."""
    with httpx.Client(base_url=base, timeout=30) as c:
        box = c.get(f"/api/sessions/{session}/scene").json()["objects"][0]
        latencies = []
        for i in range(count):
            moved = {**box, "position": [box["position"][0], box["position"][1] + 0.01 * (i % 2), 0.0]}
            begin = time.perf_counter()
            assert c.put(f"/api/sessions/{session}/scene", json={"objects": [moved]}).status_code == 200
            latencies.append(time.perf_counter() - begin)
    p50, p95 = np.percentile(np.array(latencies) * 1000, [50, 95])
    return float(p50), float(p95)


def report(merged: dict[str, list[float]]) -> None:
    """Print p50/p95 of all requests and of each endpoint (``merged``: seconds per endpoint)."""
    every = np.concatenate([np.array(v) for v in merged.values()]) * 1000
    print(
        f"  all non-learning endpoints: p50 {np.percentile(every, 50):.1f} ms, "
        f"p95 {np.percentile(every, 95):.1f} ms (target p95 < 50 ms)"
    )
    for name, values in sorted(merged.items()):
        ms = np.array(values) * 1000
        p50, p95 = np.percentile(ms, [50, 95])
        print(f"  {name:28s} n={ms.size:4d}  p50 {p50:6.1f} ms  p95 {p95:6.1f} ms")


def round_trip(base: str, components: int | str) -> dict[str, float]:
    """Create a box session, auto-demonstrate 5, train, reproduce: seconds per step."""
    times: dict[str, float] = {}
    with httpx.Client(base_url=base, timeout=300) as c:
        begin = time.perf_counter()
        sid = c.post("/api/sessions", json={"robot": "hoap3", "arm": "right", "task": "box"}).json()["id"]
        steps = [
            ("auto-demonstrate 5", "demonstrations/auto", {"count": 5, "seed": 1}),
            (f"train K={components}", "model", {"components": components}),
            ("reproduce gamma-ik", "reproductions", {"method": "gamma-ik"}),
        ]
        for name, path, body in steps:
            start = time.perf_counter()
            response = c.post(f"/api/sessions/{sid}/{path}", json=body)
            assert response.status_code == 201, response.text
            times[name] = time.perf_counter() - start
        times["total"] = time.perf_counter() - begin
        times["success"] = float(response.json()["success"])
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--requests", type=int, default=300)
    parser.add_argument("--clients", type=int, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        port = free_port()
        server, startup = start_server(Path(directory), port)
        base = f"http://{HOST}:{port}"
        try:
            load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
            print(f"{os.cpu_count()} cores, load average {load} (1, 5, 15 min) before the server started")
            print(f"start-up of studio serve: {startup:.2f} s (target < 3 s)")
            with httpx.Client(base_url=base) as c:
                sessions = [c.post("/api/sessions", json={}).json()["id"] for _ in range(args.clients)]
                for sid in sessions:
                    c.post(f"/api/sessions/{sid}/demonstrations/auto", json={"count": 1, "seed": 1})
            alone: dict[str, list[float]] = {}
            client_load(base, sessions[0], args.seconds / 5, 70, alone)
            print(f"1 client alone, {sum(map(len, alone.values()))} requests:")
            report(alone)
            p50, p95 = moving_scene(base, sessions[0])
            print(f"  PUT .../scene moving the box  p50 {p50:6.1f} ms  p95 {p95:6.1f} ms (a write each)")
            latencies: list[dict[str, list[float]]] = [{} for _ in sessions]
            threads = [
                threading.Thread(target=client_load, args=(base, sid, args.seconds, args.requests, out))
                for sid, out in zip(sessions, latencies, strict=True)
            ]
            begin = time.perf_counter()
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            wall = time.perf_counter() - begin
            merged: dict[str, list[float]] = {}
            for out in latencies:
                for name, values in out.items():
                    merged.setdefault(name, []).extend(values)
            count = sum(map(len, merged.values()))
            rate = count / wall
            print(f"{args.clients} concurrent clients, {count} requests in {wall:.1f} s ({rate:.0f} req/s)")
            report(merged)
            floor_port = free_port()
            floor = start_floor(floor_port)
            try:
                ours = health_load(base, args.clients, args.seconds / 2, args.requests)
                floor_base = f"http://{HOST}:{floor_port}"
                bare = health_load(floor_base, args.clients, args.seconds / 2, args.requests)
            finally:
                floor.terminate()
                floor.wait(30)
            print(
                f"GET /api/health from {args.clients} clients: studio {ours[0]:.0f} req/s, "
                f"p95 {ours[1]:.1f} ms | "
                f"floor, a bare FastAPI app: {bare[0]:.0f} req/s, p95 {bare[1]:.1f} ms; "
                f"ratio {bare[0] / ours[0]:.2f}x"
            )
            for components in (3, "auto"):
                times = round_trip(base, components)
                steps = ", ".join(f"{k} {v:.2f} s" for k, v in times.items() if k not in ("total", "success"))
                print(
                    f"round trip (box task, K={components}): {times['total']:.2f} s (target < 5 s): {steps}; "
                    f"reproduction success {bool(times['success'])}"
                )
        finally:
            server.terminate()
            server.wait(30)


if __name__ == "__main__":
    main()
