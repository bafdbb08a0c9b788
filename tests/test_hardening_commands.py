"""Long commands in a bounded pool of their own (issue 12, Build 4): however many wait, reads and short
commands are answered by the default pool, and a busy session holds one of the pool's threads only."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from anyio.to_thread import current_default_thread_limiter
from test_hardening_api import App, hold_lock

from studio.api.commands import COMMAND_THREADS
from studio.api.security import Settings


@pytest.fixture
def local(tmp_path: Path) -> Iterator[App]:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    yield app
    app.close()


async def _settle() -> None:
    """Let the requests sent so far reach their routes (each needs a few turns of the event loop)."""
    for _ in range(50):
        await asyncio.sleep(0.01)


def test_reads_are_answered_while_long_commands_outnumber_the_worker_threads(local: App) -> None:
    busy = local("POST", "/api/sessions", json={}).json()["id"]
    other = local("POST", "/api/sessions", json={}).json()["id"]
    release, worker = hold_lock(local, busy)

    async def scenario() -> tuple[int, int, int, list[int]]:
        count = int(current_default_thread_limiter().total_tokens) + COMMAND_THREADS
        post = local.client.post
        commands = [asyncio.create_task(post(f"/api/sessions/{busy}/model", json={})) for _ in range(count)]
        await _settle()
        try:  # a read in the default pool (a plain ``def`` route), then a short command
            read = await asyncio.wait_for(local.client.get(f"/api/sessions/{other}/model"), 30)
            short = await asyncio.wait_for(local.client.get(f"/api/sessions/{other}/recording"), 30)
        finally:
            release.set()
        waiting = sum(not c.done() for c in commands)
        answers: list[httpx.Response] = await asyncio.gather(*commands)
        return read.status_code, short.status_code, waiting, [a.status_code for a in answers]

    try:
        read, short, waiting, answers = local.loop.run_until_complete(scenario())
    finally:
        release.set()
        worker.join(30)
    assert (read, short) == (404, 200)  # no model yet; the recording's state
    assert waiting == len(answers) > 40 and set(answers) == {409}  # all waited, then: no demonstration


def test_a_busy_session_leaves_the_other_command_threads_to_other_sessions(local: App) -> None:
    busy = local("POST", "/api/sessions", json={}).json()["id"]
    other = local("POST", "/api/sessions", json={}).json()["id"]
    release, worker = hold_lock(local, busy)

    async def scenario() -> tuple[int, int]:
        post = local.client.post
        queued = [
            asyncio.create_task(post(f"/api/sessions/{busy}/model", json={})) for _ in range(COMMAND_THREADS)
        ]
        await _settle()
        try:  # the other session's long command gets a thread: the busy session holds one only
            answer = await asyncio.wait_for(post(f"/api/sessions/{other}/model", json={}), 30)
        finally:
            release.set()
        await asyncio.gather(*queued)
        return answer.status_code, sum(q.result().status_code == 409 for q in queued)

    try:
        status, refused = local.loop.run_until_complete(scenario())
    finally:
        release.set()
        worker.join(30)
    assert status == 409 and refused == COMMAND_THREADS  # "record at least one demonstration first"


def test_a_session_closed_while_idle_is_read_from_disk_off_the_event_loop(local: App) -> None:
    session_id = local("POST", "/api/sessions", json={}).json()["id"]
    manager = local.app.state.manager
    assert manager.close_idle(0.0) == 1 and manager.opened(session_id) is None
    where: list[str] = []
    open_from_disk = manager._open

    def recording_open(sid: str):  # noqa: ANN202 (the manager's own signature)
        try:
            asyncio.get_running_loop()
            where.append("event loop")
        except RuntimeError:
            where.append("worker thread")
        return open_from_disk(sid)

    manager._open = recording_open
    assert local("GET", f"/api/sessions/{session_id}/demonstrations").status_code == 200
    assert where == ["worker thread"]
    assert manager.opened(session_id) is not None  # open again: the next read takes the loop's path
    assert local("GET", f"/api/sessions/{session_id}/demonstrations").status_code == 200
    assert where == ["worker thread"]
