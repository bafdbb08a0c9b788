"""Fast in-process reproduction of issue 12's soak growth: ``--threads`` threads each loop the soak's cycle
(create a session, auto-demonstrate 2, move the box, train, gamma-IK reproduce, snapshot the recording,
delete) through :class:`~studio.session.manager.SessionManager` for ``--seconds``; RSS (and RSS after
``malloc_trim``) is printed every ``--every`` seconds, the live objects of the suspect types at the end.

    PYTHONPATH=. .venv/bin/python benchmarks/probe_leak.py [--threads 6] [--seconds 60] [--recording on|off]

Run with ``MALLOC_ARENA_MAX=2`` in the environment to test the fragmentation hypothesis. While a deleted
session waited for the cyclic collector (before 4074acb), six threads grew RSS by about 6 MB per cycle,
with ``MALLOC_ARENA_MAX=2`` too; one thread stayed flat. Add ``MALLOC_MMAP_THRESHOLD_=1048576`` for what
``studio serve`` sets since (:func:`studio.heap.fix_mmap_threshold`): 4 threads, 180 s, recording on, the
two runs side by side at load 9-14: RSS 467-495 MB without it, 441-460 MB with it, where RSS after
``malloc_trim`` is nearly RSS itself (439-458 MB): the heap keeps almost no freed memory.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import os
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

from studio.session.manager import SessionManager
from studio.store.folder import Store

SUSPECTS = ("MjModel", "MjData", "MjSpec", "Model", "Data", "Session", "Recorder", "RecordingStream", "World")


def rss_mb() -> float:
    with open("/proc/self/status") as status:
        return int(next(x for x in status if x.startswith("VmRSS:")).split()[1]) / 1024


def live_counts() -> Counter:
    """Objects of the :data:`SUSPECTS` types the garbage collector sees (call with no thread running)."""
    gc.collect()
    return Counter(
        f"{type(o).__module__}.{type(o).__name__}" for o in gc.get_objects() if type(o).__name__ in SUSPECTS
    )


def soak_cycles(manager: SessionManager, seed: int, until: float, done: Counter, recording: bool) -> None:
    """The soak's cycle, repeated until ``time.monotonic() > until``."""
    k = 0
    while time.monotonic() < until:
        k += 1
        session = manager.create()
        session.auto_demonstrate(2, seed=seed * 1000 + k)
        objects = session.scene_view()["objects"]
        objects[0]["position"][1] += 0.01
        session.set_scene(objects)
        session.train(components=2)
        session.reproduce("gamma-ik")
        if recording:
            session.recording_snapshot()
        manager.delete(session.id)
        done["cycles"] += 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=6)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--every", type=float, default=10.0)
    parser.add_argument("--recording", choices=("on", "off"), default="off")
    args = parser.parse_args()
    recording = args.recording == "on"
    trim = ctypes.CDLL("libc.so.6").malloc_trim
    manager = SessionManager(Store(Path(tempfile.mkdtemp(prefix="probe-leak-"))), recording=recording)
    print(f"{args.threads} threads, recording {args.recording}, "
          f"MALLOC_ARENA_MAX={os.environ.get('MALLOC_ARENA_MAX', '-')}")  # fmt: skip
    before, done = live_counts(), Counter()
    begin = time.monotonic()
    until = begin + args.seconds
    threads = [
        threading.Thread(target=soak_cycles, args=(manager, k, until, done, recording), daemon=True)
        for k in range(args.threads)
    ]
    for thread in threads:
        thread.start()
    print("    s  cycles  RSS [MB]  after malloc_trim [MB]")
    while any(thread.is_alive() for thread in threads):
        time.sleep(args.every)
        rss = rss_mb()
        trim(0)
        print(
            f"{time.monotonic() - begin:5.0f}  {done['cycles']:6d}  {rss:8.1f}  {rss_mb():8.1f}", flush=True
        )
    after = live_counts()
    print("live objects, end - start:", {k: after[k] - before[k] for k in sorted(after | before)})
    manager.close()


if __name__ == "__main__":
    main()
