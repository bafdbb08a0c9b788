"""The request path of #15: answers serialized once equal what their response models give, reads of a busy
session wait in the worker pool and never on the event loop, and a PUT of the same scene writes nothing."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from pydantic import TypeAdapter
from test_hardening_api import App
from test_session import synthetic_demo

from studio.api.schemas import JobPublic, RobotPublic, ScenePublic
from studio.api.security import Settings
from studio.api.teaching_schemas import CheckedDemonstrationPublic


@pytest.fixture
def local(tmp_path: Path) -> Iterator[App]:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    yield app
    app.close()


def test_answers_serialized_once_equal_their_models(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    assert local("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(0.1)).status_code == 201
    for url, model in (
        (f"/api/sessions/{sid}/scene", ScenePublic),
        ("/api/robots", list[RobotPublic]),
        (f"/api/sessions/{sid}/demonstrations", list[CheckedDemonstrationPublic]),
        (f"/api/sessions/{sid}/relearning", list[JobPublic]),
    ):
        answer = local("GET", url)
        assert answer.status_code == 200 and answer.headers["content-type"] == "application/json", url
        adapter = TypeAdapter(model)
        assert adapter.dump_python(adapter.validate_python(answer.json()), mode="json") == answer.json(), url
    robots = local("GET", "/api/robots").json()
    assert [r["name"] for r in robots] == ["hoap3", "hoap2", "robota2"]
    assert len(robots[0]["arms"]["right"]["joint_names"]) == len(robots[0]["arms"]["right"]["lower"]) > 3


def test_a_read_of_a_busy_session_leaves_the_event_loop_free(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    local("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(0.1))
    session = local.app.state.manager.get(sid)
    held, release = threading.Event(), threading.Event()

    def command() -> None:
        with session.lock:
            held.set()
            release.wait(60)

    async def reads() -> tuple[int, int, bool]:
        waiting = asyncio.create_task(local.client.get(f"/api/sessions/{sid}/demonstrations"))
        await asyncio.sleep(0.3)
        health = await asyncio.wait_for(local.client.get("/api/health"), 30)  # the loop answers meanwhile
        scene = await asyncio.wait_for(local.client.get(f"/api/sessions/{sid}/scene"), 30)  # lock-free
        blocked = not waiting.done()
        release.set()
        return (await waiting).status_code, health.status_code + scene.status_code, blocked

    worker = threading.Thread(target=command)
    worker.start()
    try:
        assert held.wait(30)
        demos, others, blocked = local.loop.run_until_complete(reads())
        assert blocked and demos == 200 and others == 400  # the listing waited for the command, not the loop
    finally:
        release.set()
        worker.join(30)


def test_putting_the_same_scene_writes_nothing(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    meta = local.app.state.manager.store.root / sid / "session.json"
    objects = local("GET", f"/api/sessions/{sid}/scene").json()["objects"]
    assert local("PUT", f"/api/sessions/{sid}/scene", json={"objects": objects}).status_code == 200
    before = meta.stat().st_mtime_ns, meta.read_bytes()
    assert local("PUT", f"/api/sessions/{sid}/scene", json={"objects": objects}).json()["objects"] == objects
    assert (meta.stat().st_mtime_ns, meta.read_bytes()) == before
    moved = [{**objects[0], "position": [objects[0]["position"][0], objects[0]["position"][1] + 0.02, 0.0]}]
    answer = local("PUT", f"/api/sessions/{sid}/scene", json={"objects": moved + objects[1:]})
    assert answer.status_code == 200 and meta.read_bytes() != before[1]
    y = answer.json()["objects"][0]["position"][1]
    assert y == pytest.approx(objects[0]["position"][1] + 0.02)
    assert local("GET", f"/api/sessions/{sid}").json()["scene"]["objects"][0]["position"][1] == pytest.approx(
        y
    )


def test_putting_the_same_scene_while_recording_is_still_refused(local: App) -> None:
    sid = local("POST", "/api/sessions", json={}).json()["id"]
    objects = local("GET", f"/api/sessions/{sid}/scene").json()["objects"]
    assert local("POST", f"/api/sessions/{sid}/recording/start").status_code == 200
    answer = local("PUT", f"/api/sessions/{sid}/scene", json={"objects": objects})
    assert answer.status_code == 409 and "recorded" in answer.json()["detail"]
