"""Crash loop of issue 12: ``kill -9`` a real ``studio serve`` (Rerun on) at random moments while a client
makes changes, then check that every acknowledged (2xx) change is in the session's data and its recording.

Each round restarts the server on the same sessions folder (it must start: the folder lock must not be left
stale by the killed process), a client thread fires changes (``POST demonstrations/auto`` with count 1, a CSV
upload, ``PUT scene``, ``POST model``) and the server is killed after a seeded random delay. At the end the
server is started once more: every acknowledged demonstration, scene and model must be in the GET routes and
in ``recording.rrd`` (read back with :class:`rerun.chunk.RrdReader`), and ``rerun rrd verify`` must accept
the file (also checked after each kill, on the raw file the crash left: ``raw verify failures``).

    .venv/bin/python benchmarks/bench_crash.py [--kills 30] [--seed 1] [--window 3.0]
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
RERUN = Path(sys.executable).with_name("rerun")


class Server:
    """``python -m studio.cli serve`` on a free loopback port, in a process group of its own."""

    def __init__(self, folder: Path, wait: float = 120.0) -> None:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN": "on"}
        command = [sys.executable, "-m", "studio.cli", "serve", "--port", "0", "--viser-port", "0"]
        self.log = (folder.parent / f"{folder.name}.log").open("a")  # the servers' stderr, kept
        self.process = subprocess.Popen(
            [*command, "--sessions", str(folder)],
            stdout=subprocess.PIPE, stderr=self.log, text=True, env=env, cwd=ROOT,
            start_new_session=True,
        )  # fmt: skip
        line = self.process.stdout.readline() if self.process.stdout else ""
        if "open " not in line:
            self.process.kill()
            raise RuntimeError(f"studio serve did not start: {line!r} (its stderr: {self.log.name})")
        self.base = line.split("open ")[1].strip().split("?")[0].rstrip("/")
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{self.base}/api/health", timeout=10).status_code == 200:
                    return
            except httpx.TransportError:
                time.sleep(0.1)
        self.kill()
        raise RuntimeError(f"studio serve did not answer /api/health within {wait} s")

    def kill(self) -> None:
        """``kill -9`` the server, then (cleanup) anything it left in its process group."""
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(60)
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def stop(self) -> None:
        """A clean stop (SIGTERM): the recording gets its footer."""
        self.process.terminate()
        try:
            self.process.wait(60)
        except subprocess.TimeoutExpired:
            self.kill()


class Changes:
    """Fires changes at one session until stopped; keeps each one answered 2xx."""

    def __init__(self, base: str, sid: str, rng: random.Random, csv: str) -> None:
        self.base, self.sid, self.rng, self.csv = base, sid, rng, csv
        self.demonstrations: set[int] = set()
        self.scenes: list[list[float]] = []  # acknowledged box positions, in order
        self.attempted_scenes: list[list[float]] = []  # box positions sent, acknowledged or not
        self.last_scene = -1  # index in attempted_scenes of the last acknowledged one
        self.models: list[float] = []  # "trained" of each acknowledged model [s since the epoch]
        self.stop = threading.Event()

    def run(self, scene: list[dict[str, Any]]) -> None:
        url = f"{self.base}/api/sessions/{self.sid}"
        with httpx.Client(timeout=120) as http:
            while not self.stop.is_set():
                kind = self.rng.choice(("auto", "upload", "scene", "model"))
                try:
                    if kind == "auto":
                        r = http.post(
                            f"{url}/demonstrations/auto", json={"count": 1, "seed": self.rng.randrange(10**6)}
                        )
                        if r.is_success:
                            self.demonstrations.update(d["index"] for d in r.json())
                    elif kind == "upload":
                        r = http.post(f"{url}/demonstrations/csv", content=self.csv.encode(),
                                      headers={"content-type": "text/csv"})  # fmt: skip
                        if r.is_success:
                            self.demonstrations.add(r.json()["index"])
                    elif kind == "scene":
                        objects = [dict(o) for o in scene]
                        box = objects[0]
                        box["position"] = [
                            box["position"][0] + self.rng.uniform(-0.02, 0.02),
                            *box["position"][1:],
                        ]
                        self.attempted_scenes.append(box["position"])
                        r = http.put(f"{url}/scene", json={"objects": objects})
                        if r.is_success:  # as placed (resting kinds snap onto the table)
                            self.scenes.append(r.json()["objects"][0]["position"])
                            self.last_scene = len(self.attempted_scenes) - 1
                    else:
                        r = http.post(f"{url}/model", json={"components": 2, "seed": 1})
                        if r.is_success:
                            self.models.append(r.json()["trained"])
                    if not r.is_success and r.status_code != 422:
                        print(f"  {kind}: {r.status_code} {r.text[:200]}")
                except httpx.TransportError:
                    return  # the server died


def read_recording(path: Path) -> tuple[set[int], list[list[float]], list[float]]:
    """Demonstration indices, box centres and GMM wall-clock times [s] in an .rrd."""
    from rerun.chunk import RrdReader

    demos: set[int] = set()
    boxes: list[list[float]] = []
    gmm_times: set[float] = set()
    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path.strip("/")
        parts = entity.split("/")
        batch = chunk.to_record_batch()
        if entity.startswith("world/demonstrations/") and parts[-1] == "hand_path":
            demos.add(int(parts[2]))
        elif entity.startswith("world/scene/") and "Boxes3D:centers" in batch.schema.names:
            boxes += [v[0] for v in batch.column("Boxes3D:centers").to_pylist() if v]
        elif entity.startswith("world/gmm/") and "wall_clock" in batch.schema.names:
            gmm_times.update(v / 1e9 for v in batch.column("wall_clock").to_numpy().astype("int64"))
    return demos, boxes, sorted(gmm_times)


def verify(path: Path) -> bool:
    out = subprocess.run(
        [str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120
    )
    return out.returncode == 0


def near(a: list[float], b: list[float], tol: float = 1e-4) -> bool:
    return len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


def crash_loop(kills: int, seed: int, window: float, folder: Path) -> dict[str, Any]:
    """Run the loop in ``folder``; return the figures."""
    rng = random.Random(seed)
    figures: dict[str, Any] = defaultdict(int, seed=seed)
    server = Server(folder)
    with httpx.Client(base_url=server.base, timeout=120) as http:
        sid = http.post("/api/sessions", json={}).raise_for_status().json()["id"]
        http.post(f"/api/sessions/{sid}/demonstrations/auto", json={"count": 2, "seed": 1}).raise_for_status()
        csv = http.get(f"/api/sessions/{sid}/demonstrations/0.csv").raise_for_status().text
        scene = http.get(f"/api/sessions/{sid}/scene").raise_for_status().json()["objects"]
    changes = Changes(server.base, sid, rng, csv)
    changes.demonstrations.update((0, 1))
    server.kill()
    for _ in range(kills):
        try:
            server = Server(folder)
        except RuntimeError as error:  # a stale lock, or any failed start
            figures["failed starts"] += 1
            print(f"  start failed: {error}")
            continue
        changes.base = server.base
        changes.stop.clear()
        thread = threading.Thread(target=changes.run, args=(scene,), daemon=True)
        thread.start()
        time.sleep(rng.uniform(0.0, window))
        server.kill()
        figures["kills"] += 1
        changes.stop.set()
        thread.join(130)
        if not verify(folder / sid / "recording.rrd"):
            figures["raw verify failures"] += 1
    server = Server(folder)
    try:
        with httpx.Client(base_url=server.base, timeout=120) as http:
            url = f"/api/sessions/{sid}"
            data_demos = {d["index"] for d in http.get(f"{url}/demonstrations").raise_for_status().json()}
            data_box = http.get(f"{url}/scene").raise_for_status().json()["objects"][0]["position"]
            model = http.get(f"{url}/model")
            data_trained = model.json()["trained"] if model.is_success else None
    finally:
        server.stop()
    path = folder / sid / "recording.rrd"
    rec_demos, rec_boxes, gmm_times = read_recording(path)
    figures["verify failures"] = int(not verify(path))
    missing_data = sorted(changes.demonstrations - data_demos)
    # The scene on disk is the last acknowledged one, or a later one whose answer the kill cut off.
    later = changes.attempted_scenes[changes.last_scene + 1 :]
    scene_ok = not changes.scenes or any(near(data_box[:2], p[:2]) for p in [changes.scenes[-1], *later])
    model_ok = not changes.models or (data_trained is not None and data_trained >= changes.models[-1])
    missing_rec_demos = sorted(changes.demonstrations - rec_demos)
    missing_rec_scenes = [p for p in changes.scenes if not any(near(p, b) for b in rec_boxes)]
    missing_rec_models = [t for t in changes.models if not any(t - 1 <= g <= t + 60 for g in gmm_times)]
    figures.update(
        acknowledged=len(changes.demonstrations) + len(changes.scenes) + len(changes.models),
        demonstrations=len(changes.demonstrations),
        scenes=len(changes.scenes),
        models=len(changes.models),
        missing_from_data=len(missing_data) + (not scene_ok) + (not model_ok),
        missing_from_recording=len(missing_rec_demos) + len(missing_rec_scenes) + len(missing_rec_models),
        details={
            "data demonstrations": missing_data,
            "data scene ok": scene_ok,
            "data model ok": model_ok,
            "recording demonstrations": missing_rec_demos,
            "recording scenes": missing_rec_scenes,
            "recording models": missing_rec_models,
        },
    )
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kills", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--window", type=float, default=5.0, help="kill within this many seconds of a start")
    parser.add_argument("--keep", action="store_true", help="keep the sessions folder and the servers' log")
    args = parser.parse_args()
    print(f"load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    folder = Path(tempfile.mkdtemp(prefix="bench-crash-"))
    started = time.perf_counter()
    try:
        f = crash_loop(args.kills, args.seed, args.window, folder)
    finally:
        if args.keep:
            print(f"kept {folder} and {folder}.log")
        else:
            shutil.rmtree(folder, ignore_errors=True)
            Path(f"{folder}.log").unlink(missing_ok=True)
    print(
        f"kills {f['kills']}, failed starts {f['failed starts']}, acknowledged changes {f['acknowledged']} "
        f"({f['demonstrations']} demonstrations, {f['scenes']} scenes, {f['models']} models), "
        f"missing from data {f['missing_from_data']}, missing from recording {f['missing_from_recording']} "
        f"(target 0 and 0), verify failures {f['verify failures']} (raw after a kill: "
        f"{f['raw verify failures']}), seed {f['seed']}, {time.perf_counter() - started:.0f} s"
    )
    if f["missing_from_data"] or f["missing_from_recording"]:
        print(f"missing: {f['details']}")


if __name__ == "__main__":
    main()
