"""Acknowledged changes survive ``kill -9`` (issue 12, point 5; the loop of 30 is benchmarks/bench_crash.py).

Three times: a real ``studio serve`` (Rerun on) is started on the same sessions folder (so the folder lock
is not left stale by a killed server), makes changes, and is killed at a seeded random moment. Every change
answered 2xx must then be in the session's data and in its recording, which ``rerun rrd verify`` accepts.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import numpy as np
import rerun as rr
import rerun_bindings
from rerun.chunk import RrdReader

from studio.store.record import Recorder

ROOT = Path(__file__).resolve().parents[1]
WAIT = 180.0  # generous: the machine may be loaded


def start(folder: Path) -> tuple[subprocess.Popen, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "on"}
    command = [sys.executable, "-m", "studio.cli", "serve", "--port", "0", "--viser-port", "0"]
    server = subprocess.Popen(
        [*command, "--sessions", str(folder)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT, start_new_session=True,
    )  # fmt: skip
    line = server.stdout.readline() if server.stdout else ""
    if "open " not in line:
        server.kill()
        raise AssertionError(f"studio serve did not start: {line!r} {server.stderr.read()[-600:]}")
    base = line.split("open ")[1].strip().split("?")[0].rstrip("/")
    deadline = time.monotonic() + WAIT
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{base}/api/health", timeout=10).status_code == 200:
                return server, base
        except httpx.TransportError:
            time.sleep(0.2)
    kill(server)
    raise AssertionError("studio serve did not answer /api/health")


def kill(server: subprocess.Popen) -> None:
    server.send_signal(signal.SIGKILL)
    server.wait(60)
    try:
        os.killpg(server.pid, signal.SIGKILL)  # anything it left in its group
    except ProcessLookupError:
        pass


def fire(url: str, acknowledged: dict[str, list], stop: threading.Event, rng: random.Random) -> None:
    """Demonstrate, move the box and train until the server dies; keep what was answered 2xx."""
    with httpx.Client(timeout=WAIT) as http:
        while not stop.is_set():
            try:
                r = http.post(f"{url}/demonstrations/auto", json={"count": 1, "seed": rng.randrange(1000)})
                if r.is_success:
                    acknowledged["demonstrations"] += [d["index"] for d in r.json()]
                scene = http.get(f"{url}/scene").json()["objects"]
                scene[0]["position"][0] += rng.uniform(-0.02, 0.02)
                r = http.put(f"{url}/scene", json={"objects": scene})
                if r.is_success:  # as placed (resting kinds snap onto the table)
                    acknowledged["scenes"].append(r.json()["objects"][0]["position"])
                if http.post(f"{url}/model", json={"components": 2, "seed": 1}).is_success:
                    acknowledged["models"].append(1)
            except (httpx.TransportError, ValueError):
                return


def test_acknowledged_changes_survive_three_kills(tmp_path: Path) -> None:
    rng = random.Random(3)
    server, base = start(tmp_path)
    sid = httpx.post(f"{base}/api/sessions", json={}, timeout=WAIT).raise_for_status().json()["id"]
    url = f"{base}/api/sessions/{sid}"
    acknowledged: dict[str, list] = {"demonstrations": [], "scenes": [], "models": []}
    kill(server)
    for _ in range(3):
        server, base = start(tmp_path)  # a stale lock would refuse this start
        url = f"{base}/api/sessions/{sid}"
        r = httpx.post(f"{url}/demonstrations/auto", json={"count": 1}, timeout=WAIT).raise_for_status()
        acknowledged["demonstrations"] += [d["index"] for d in r.json()]  # at least one per round
        stop = threading.Event()
        thread = threading.Thread(target=fire, args=(url, acknowledged, stop, rng), daemon=True)
        thread.start()
        time.sleep(rng.uniform(0.0, 2.0))
        kill(server)
        stop.set()
        thread.join(WAIT)
    server, base = start(tmp_path)
    try:
        url = f"{base}/api/sessions/{sid}"
        demos = {d["index"] for d in httpx.get(f"{url}/demonstrations", timeout=WAIT).json()}
        model = httpx.get(f"{url}/model", timeout=WAIT)
    finally:
        server.terminate()
        server.wait(WAIT)
    assert len(acknowledged["demonstrations"]) >= 3
    assert set(acknowledged["demonstrations"]) <= demos
    if acknowledged["models"]:  # a training whose answer the kill cut off may be on disk too
        assert model.status_code == 200
    path = tmp_path / sid / "recording.rrd"
    recorded, boxes = set(), []
    for chunk in RrdReader(path).stream():
        parts = chunk.entity_path.strip("/").split("/")
        if parts[:2] == ["world", "demonstrations"] and parts[-1] == "hand_path":
            recorded.add(int(parts[2]))
        elif parts[:2] == ["world", "scene"] and "Boxes3D:centers" in chunk.to_record_batch().schema.names:
            boxes += [v[0] for v in chunk.to_record_batch().column("Boxes3D:centers").to_pylist() if v]
    assert set(acknowledged["demonstrations"]) <= recorded
    for position in acknowledged["scenes"]:
        assert any(max(abs(a - b) for a, b in zip(position, box, strict=True)) < 1e-4 for box in boxes), (
            position
        )
    rerun = Path(sys.executable).with_name("rerun")
    verified = subprocess.run([str(rerun), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verified.returncode == 0, verified.stderr[-600:]


def demonstrations_in(path: Path) -> set[int]:
    parts = (c.entity_path.strip("/").split("/") for c in RrdReader(path).stream())
    return {int(p[2]) for p in parts if p[:2] == ["world", "demonstrations"] and p[-1] == "hand_path"}


def test_a_kill_during_the_carry_loses_no_recording(tmp_path: Path) -> None:
    """Killed while a reopened recording carries the earlier one in, the new file holds only a part of it
    and the earlier one is still aside: the next open carries the earlier one, not the part."""
    path = tmp_path / "recording.rrd"
    t, q = np.linspace(0.0, 1.0, 20), np.zeros((20, 2))
    with Recorder(path, "s") as recorder:
        for k in range(3):
            recorder.log_demonstration(k, t, ["a", "b"], q, np.zeros((20, 3)))
    path.rename(path.with_name("recording.previous.rrd"))  # what the reopen did, before the kill
    part = rr.RecordingStream("rbd-studio", recording_id="s")  # the part it had written: no demonstration
    rerun_bindings.save(path=str(path), default_blueprint=None, recording=part.to_native())
    part.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    part.flush(timeout_sec=30.0)
    part.disconnect()
    assert demonstrations_in(path) == set()
    with Recorder(path, "s") as recorder:  # the start after the crash
        recorder.log_demonstration(3, t, ["a", "b"], q, np.zeros((20, 3)))
    assert demonstrations_in(path) == {0, 1, 2, 3}
    assert not path.with_name("recording.previous.rrd").exists()
