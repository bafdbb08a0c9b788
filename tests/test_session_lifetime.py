"""Issue 12's soak: a session's objects (the session, its recorder, its simulated worlds) die with it, so
create/delete cycles keep nothing alive; and ``studio serve`` caps glibc's malloc arenas and maps large
blocks on their own, so a deleted session's MuJoCo data goes back to the system."""

from __future__ import annotations

import asyncio
import gc
import os
import subprocess
import sys
import weakref
from pathlib import Path

import pytest
from test_session import synthetic_demo, toy_rollout

from studio.session.manager import SessionManager
from studio.sim.world import World
from studio.store.folder import Store
from studio.store.record import Recorder


def live(kind: type) -> int:
    gc.collect()
    return sum(1 for o in gc.get_objects() if isinstance(o, kind))


def test_create_delete_cycles_leave_no_session_recorder_or_world_alive(tmp_path: Path) -> None:
    """Freed by reference counting at delete, without the cyclic collector: its full passes grow rare as
    the heap grows, and a World's MuJoCo model and data (native memory) then pile up (issue 12's soak)."""
    m = SessionManager(Store(tmp_path), recording=True, rollout=toy_rollout())
    worlds, recorders = live(World), live(Recorder)
    gone: list[weakref.ref] = []
    gc.disable()
    try:
        for k in range(4):
            s = m.create()
            s.upload_demonstration(synthetic_demo(0.1 + 0.05 * k))
            s.upload_demonstration(synthetic_demo(0.2 + 0.05 * k))
            s.train(components=1)
            objects = s.scene_view()["objects"]
            objects[0]["position"][1] += 0.01
            s.set_scene(objects)  # builds the session's World
            assert len(s.recording_snapshot()) > 1000
            gone += [weakref.ref(s), weakref.ref(s.recorder), weakref.ref(s._world)]
            m.delete(s.id)
            del s
        assert [r for r in gone if r() is not None] == []
    finally:
        gc.enable()
    assert live(World) <= worlds + 1 and live(Recorder) == recorders  # at most one World cached per robot
    m.close()


HEAPS = """
import ctypes, os, sys, tempfile, threading
from studio.heap import cap_malloc_arenas
capped = cap_malloc_arenas(2) if sys.argv[1] == "cap" else False
barrier, kept = threading.Barrier(12), []
def worker():
    kept.append(bytearray(4096))  # malloc'd in this thread's arena
    barrier.wait()
threads = [threading.Thread(target=worker) for _ in range(12)]
[t.start() for t in threads]
[t.join() for t in threads]
libc = ctypes.CDLL("libc.so.6")
libc.fopen.restype = ctypes.c_void_p
path = tempfile.mktemp()
stream = libc.fopen(path.encode(), b"w")
libc.malloc_info(0, ctypes.c_void_p(stream))
libc.fclose(ctypes.c_void_p(stream))
print(capped, open(path).read().count("<heap nr="))
os.remove(path)
"""


def malloc_script(script: str, mode: str) -> list[str]:
    """The words ``script`` prints in a fresh interpreter, run with ``mode`` and no ``MALLOC_*`` settings."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    run = subprocess.run([sys.executable, "-c", script, mode], capture_output=True, text=True, env=env,
                         cwd=Path(__file__).resolve().parents[1], timeout=120, check=True)  # fmt: skip
    return run.stdout.split()


def heaps(mode: str) -> tuple[str, int]:
    capped, count = malloc_script(HEAPS, mode)
    return capped, int(count)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc arenas")
def test_serve_caps_the_malloc_arenas_that_worker_threads_spread_memory_over() -> None:
    assert heaps("cap") == ("True", 2)
    capped, uncapped = heaps("none")
    assert capped == "False" and uncapped > 4  # glibc's default: one arena per thread, up to 8 per core


LIBC = """
import ctypes, sys
libc = ctypes.CDLL("libc.so.6")
libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t]
libc.free.argtypes, libc.memset.argtypes = [ctypes.c_void_p], [ctypes.c_void_p, ctypes.c_int, ctypes.c_size_t]
def rss():
    with open("/proc/self/status") as status:
        return int(next(x for x in status if x.startswith("VmRSS:")).split()[1]) / 1024
"""
"""The prelude of the malloc scripts: libc's malloc, free and memset, and this process's RSS [MB]."""

FREED = LIBC + """
from studio.heap import fix_mmap_threshold
fixed = fix_mmap_threshold() if sys.argv[1] == "fix" else False
size = 20 << 20  # about a HOAP-3 session's MjData (a 14 MB arena, a 5 MB buffer)
first = libc.malloc(size); libc.memset(first, 1, size); libc.free(first)  # a first session, deleted
before = rss()
block = libc.malloc(size); libc.memset(block, 1, size)  # the next session's
pin = libc.malloc(4096)  # anything allocated after it, still alive
libc.free(block)
print(fixed, round(rss() - before, 1))
"""


def kept_mb(mode: str) -> tuple[str, float]:
    fixed, kept = malloc_script(FREED, mode)
    return fixed, float(kept)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")
def test_serve_gives_a_freed_session_world_back_to_the_system() -> None:
    fixed, kept = kept_mb("fix")
    assert fixed == "True" and kept < 2  # mapped on its own, unmapped when freed
    fixed, kept = kept_mb("none")
    assert fixed == "False" and kept > 15  # glibc's default: from the heap, below a live block: kept


TRIMMED = LIBC + """
from studio.heap import fix_mmap_threshold, trim_heap
fix_mmap_threshold()
before = rss()
blocks = [libc.malloc(64 << 10) for _ in range(1600)]  # a command's arrays: 100 MB under the mmap threshold
for block in blocks:
    libc.memset(block, 1, 64 << 10)
for k, block in enumerate(blocks):
    if k % 16:  # what the command frees; every 16th block stays alive (a session's state)
        libc.free(block)
freed = rss()
ran = trim_heap(every=0.0) if sys.argv[1] == "trim" else False
print(ran, round(freed - before, 1), round(rss() - before, 1))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")
def test_a_trim_gives_back_the_pages_freed_between_live_blocks() -> None:
    ran, freed, trimmed = malloc_script(TRIMMED, "trim")
    assert ran == "True" and float(freed) > 80  # free() keeps the pages between live blocks mapped
    assert float(trimmed) < 20  # malloc_trim hands them back; the live 6 MB stay
    ran, freed, untrimmed = malloc_script(TRIMMED, "none")
    assert ran == "False" and float(untrimmed) > 80


def test_every_long_command_ends_with_a_trim(monkeypatch: pytest.MonkeyPatch) -> None:
    from studio.api import commands

    calls: list[str] = []
    monkeypatch.setattr(commands, "trim_heap", lambda: calls.append("trim"))

    def failing() -> None:
        calls.append("command")
        raise ValueError("a command's error")

    async def two_commands() -> int:
        pool = commands.CommandPool()  # made on the event loop, as the app's lifespan does
        answer = await pool.run(None, lambda: calls.append("command") or 7)
        with pytest.raises(ValueError, match="a command's error"):
            await pool.run(None, failing)
        return answer

    assert asyncio.run(two_commands()) == 7
    assert calls == ["command", "trim", "command", "trim"]
