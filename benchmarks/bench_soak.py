"""Soak of issue 12: a real ``studio serve`` (Rerun on) driven for ``--minutes`` by ``--clients`` clients
doing a classroom's mix, with the server's RSS, threads and file descriptors printed every minute.

Each client loops: create a session, auto-demonstrate 2, move the box (``PUT scene``), teach (``POST model``),
reproduce (gamma-IK), read (the session, its demonstrations, the listing), download ``recording.rrd``, delete
the session. Target: RSS growth < 5 % from the end of the first minute (warm-up: numba's kernels, the first
recording, the first GMM) to the end of the run; threads and fds back to their level after the first minute.
The figures are read from ``/proc/<pid>`` of the server; ``GET /api/admin/health`` says how many sessions
are open.

    .venv/bin/python benchmarks/bench_soak.py [--minutes 10] [--clients 10]
"""

from __future__ import annotations

import argparse
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ADMIN = secrets.token_hex(16)


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "on", "STUDIO_ADMIN_TOKEN": ADMIN}
    command = [sys.executable, "-m", "studio.cli", "serve", "--sessions", str(folder), "--port", "0"]
    server = subprocess.Popen(
        [*command, "--viser-port", "0"], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT
    )
    line = server.stdout.readline() if server.stdout else ""
    if "open " not in line:
        server.kill()
        raise SystemExit(f"studio serve did not start: {line!r}")
    base = line.split("open ")[1].strip().rstrip("/")
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{base}/api/health", timeout=5).status_code == 200:
                return server, base
        except httpx.TransportError:
            time.sleep(0.2)
    server.kill()
    raise SystemExit("studio serve did not answer /api/health within 120 s")


def process_figures(pid: int) -> tuple[float, int, int]:
    """(RSS [MB], OS threads, open fds) of process ``pid``."""
    with open(f"/proc/{pid}/status") as status:
        rss = int(next(x for x in status if x.startswith("VmRSS:")).split()[1]) / 1024
    return rss, len(os.listdir(f"/proc/{pid}/task")), len(os.listdir(f"/proc/{pid}/fd"))


SAMPLE_EVERY = 2.0
"""Seconds between two RSS samples of the sampler beside the per-minute rows."""


def sample_rss(pid: int, stop: threading.Event, samples: list[tuple[float, float]]) -> None:
    """Append (time [s], RSS [MB]) of process ``pid`` every :data:`SAMPLE_EVERY` until ``stop``."""
    while not stop.wait(SAMPLE_EVERY):
        try:
            samples.append((time.monotonic(), process_figures(pid)[0]))
        except (FileNotFoundError, ProcessLookupError, StopIteration):
            return


def minute_spread(
    samples: list[tuple[float, float]], started: float, minute: int
) -> tuple[float, float, float]:
    """(min, median, max) RSS [MB] of the samples taken during ``minute`` (1 = the first)."""
    inside = sorted(r for t, r in samples if 60 * (minute - 1) <= t - started < 60 * minute)
    return (inside[0], inside[len(inside) // 2], inside[-1]) if inside else (float("nan"),) * 3


def classroom_client(base: str, seed: int, stop: threading.Event, done: Counter, errors: Counter) -> None:
    """One learner, looping through the classroom's mix until ``stop``."""
    with httpx.Client(base_url=base, timeout=300) as http:
        round_ = 0
        while not stop.is_set():
            round_ += 1
            try:
                sid = http.post("/api/sessions", json={}).raise_for_status().json()["id"]
                api = f"/api/sessions/{sid}"
                auto = {"count": 2, "seed": seed * 1000 + round_}
                http.post(f"{api}/demonstrations/auto", json=auto).raise_for_status()
                objects = http.get(f"{api}/scene").raise_for_status().json()["objects"]
                objects[0]["position"][1] += 0.01
                http.put(f"{api}/scene", json={"objects": objects}).raise_for_status()
                http.post(f"{api}/model", json={"components": 2}).raise_for_status()
                http.post(f"{api}/reproductions", json={"method": "gamma-ik"}).raise_for_status()
                for url in (api, f"{api}/demonstrations", "/api/sessions"):
                    http.get(url).raise_for_status()
                recording = http.get(f"{api}/recording.rrd").raise_for_status()
                assert len(recording.content) > 1000
                http.delete(api).raise_for_status()
                done["cycles"] += 1
                done[seed] += 1
            except (httpx.HTTPError, AssertionError, KeyError) as error:
                errors[type(error).__name__ + ": " + str(error)[:120]] += 1
                time.sleep(1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--clients", type=int, default=10)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.clients} clients")
    folder = Path(tempfile.mkdtemp(prefix="bench-soak-"))
    server, base = start_server(folder)
    stop, done, errors = threading.Event(), Counter(), Counter()
    clients = [
        threading.Thread(target=classroom_client, args=(base, k, stop, done, errors), daemon=True)
        for k in range(args.clients)
    ]
    rows: list[tuple[float, int, int]] = []
    samples: list[tuple[float, float]] = []
    sampling = threading.Event()
    warm = 0  # the first minute by whose end every client had finished a cycle (all warmed up)
    try:
        print("minute  cycles  errors  RSS [MB]  threads  fds  open  load  RSS in the minute: min median max")
        rows.append(process_figures(server.pid))
        print(f"{0:6d}  {0:6d}  {0:6d}  {rows[0][0]:8.0f}  {rows[0][1]:7d}  {rows[0][2]:3d}     -  "
              f"{os.getloadavg()[0]:4.1f}")  # fmt: skip
        for client in clients:
            client.start()
        started = time.monotonic()
        threading.Thread(target=sample_rss, args=(server.pid, sampling, samples), daemon=True).start()
        for minute in range(1, int(round(args.minutes)) + 1):
            time.sleep(max(0.0, started + 60 * minute - time.monotonic()))
            rows.append(process_figures(server.pid))
            try:  # the server may be slow to answer under load: the /proc figures do not need it
                health = httpx.get(f"{base}/api/admin/health", headers={"x-admin-token": ADMIN}, timeout=120)
                opened = str(health.json()["open_sessions"])
            except httpx.HTTPError:
                opened = "-"
            rss, threads, fds = rows[-1]
            warm = warm or (minute if min(done[k] for k in range(args.clients)) > 0 else 0)
            low, median, high = minute_spread(samples, started, minute)
            print(
                f"{minute:6d}  {done['cycles']:6d}  {sum(errors.values()):6d}  {rss:8.0f}  {threads:7d}  "
                f"{fds:3d}  {opened:>4s}  {os.getloadavg()[0]:4.1f}  {low:5.0f} {median:5.0f} {high:5.0f}",
                flush=True,
            )
        stop.set()
        sampling.set()
        for client in clients:
            client.join(300)
        time.sleep(2)
        rows.append(process_figures(server.pid))
        if len(rows) > 2:
            first, last = rows[1], rows[-2]
            growth = 100 * (last[0] - first[0]) / first[0]
            peak = max(r[0] for r in rows[1:])
            print(
                f"RSS after minute 1: {first[0]:.0f} MB -> {last[0]:.0f} MB at the end ({growth:+.1f} %, "
                f"target < 5 %), peak {peak:.0f} MB; threads {first[1]} -> {last[1]}, fds {first[2]} -> "
                f"{last[2]}; {done['cycles']} cycles; once the clients stopped: {rows[-1][1]} threads, "
                f"{rows[-1][2]} fds, {rows[-1][0]:.0f} MB"
            )
        if 1 < warm < len(rows) - 2:  # on a busy machine the first minute may end before any cycle
            base = rows[warm][0]
            print(
                f"RSS after minute {warm}, the first by which every client had finished a cycle: "
                f"{base:.0f} MB -> {rows[-2][0]:.0f} MB ({100 * (rows[-2][0] - base) / base:+.1f} %), peak "
                f"{max(r[0] for r in rows[warm:-1]):.0f} MB"
            )
        minutes = int(round(args.minutes))
        if minutes >= 3:
            second, last = minute_spread(samples, started, 2)[1], minute_spread(samples, started, minutes)[1]
            after = np.array([(t - started, r) for t, r in samples if t - started >= 60])
            slope = 60 * np.polyfit(after[:, 0], after[:, 1], 1)[0]
            print(
                f"RSS median over a minute ({len(samples)} samples, one every {SAMPLE_EVERY:.0f} s): "
                f"minute 2 {second:.0f} MB -> minute {minutes} {last:.0f} MB "
                f"({100 * (last - second) / second:+.1f} %); trend after minute 1 (least squares): "
                f"{slope:+.1f} MB/min"
            )
        for reason, count in errors.most_common(5):
            print(f"  error x{count}: {reason}")
    finally:
        stop.set()
        server.terminate()
        try:
            server.wait(120)  # uvicorn lets the requests in flight finish
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(30)
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
