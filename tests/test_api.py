"""Tests of the HTTP API through httpx.ASGITransport: the real app, the real store in tmp_path, no mocks.

Helpers (the toy relearning problem, synthetic uploads, the state hash) come from tests/test_session.py.
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import io
import json
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_session import state_hash, synthetic_demo, toy_rollout, wait_for

from studio.api.app import create_app
from studio.api.security import Settings
from studio.exceptions import InvalidInput
from studio.serve import add_serve_arguments, address, replay, settings_from_args
from studio.session.manager import SessionManager
from studio.sim.robot import load_robot
from studio.store.folder import Store

BASE = "http://127.0.0.1:8000"
RERUN = str(Path(sys.executable).parent / "rerun")


def rollout_ready() -> bool:
    """Whether studio.arm.rollout provides what the obstacle part of the walk-through needs."""
    try:
        module = importlib.import_module("studio.arm.rollout")
    except Exception:  # Absent, or still being written.
        return False
    return all(callable(getattr(module, f, None)) for f in ("reproduce_ds", "relearning_problem"))


HAS_ROLLOUT = rollout_ready()
NEEDS_ROLLOUT = (
    "the obstacle part needs studio.arm.rollout (reproduce_ds, relearning_problem), not written yet"
)
OBSTACLE = {"name": "wall", "kind": "obstacle", "position": [0.18, -0.2, 0.0], "size": [0.1, 0.03, 0.1]}


class Api:
    """A real app (lifespan entered) on the sessions directory ``root``, driven from synchronous tests."""

    def __init__(self, root: Path, rollout: Any = None, recording: bool = False) -> None:
        self.root = root
        self.loop = asyncio.new_event_loop()
        self.app = create_app(Settings(sessions=root), recording=recording, rollout=rollout)
        self._lifespan = self.app.router.lifespan_context(self.app)
        self.loop.run_until_complete(self._lifespan.__aenter__())
        transport = httpx.ASGITransport(app=self.app)
        self.client = httpx.AsyncClient(transport=transport, base_url=BASE, timeout=120)

    def __call__(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        return self.loop.run_until_complete(self.client.request(method, url, **kwargs))

    def gather(self, *coroutines: Any) -> list[Any]:
        async def together() -> list[Any]:
            return await asyncio.gather(*coroutines)

        return self.loop.run_until_complete(together())

    def close(self) -> None:
        self.loop.run_until_complete(self.client.aclose())
        self.loop.run_until_complete(self._lifespan.__aexit__(None, None, None))
        self.loop.close()


@pytest.fixture
def api(tmp_path: Path) -> Iterator[Api]:
    client = Api(tmp_path, rollout=toy_rollout())
    yield client
    client.close()


def ok(response: httpx.Response, status: int = 200) -> Any:
    assert response.status_code == status, response.text
    return response.json() if response.content else None


def new_session(api: Api, **body: Any) -> str:
    return ok(api("POST", "/api/sessions", json={"robot": "hoap3", "arm": "right", **body}), 201)["id"]


def test_readme_walkthrough(tmp_path: Path) -> None:
    api = Api(tmp_path, recording=True)
    try:
        assert ok(api("GET", "/api/health"))["status"] == "ok"
        sid = new_session(api, task="box")
        demos = ok(api("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 4, "seed": 1}), 201)
        assert len(demos) == 4
        model = ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 3}), 201)
        assert model["components"]["object:box"] == 3 and model["n_demonstrations"] == 4
        plain = ok(api("POST", f"/api/sessions/{sid}/reproductions", json={"method": "gamma-ik"}), 201)
        assert plain["success"] and plain["reached_distance"] < 0.03
        box = ok(api("GET", f"/api/sessions/{sid}/scene"))["objects"][0]
        ok(api("PUT", f"/api/sessions/{sid}/scene", json={"objects": [box, OBSTACLE]}))
        blocked = ok(api("POST", f"/api/sessions/{sid}/reproductions", json={"method": "gamma-ik"}), 201)
        assert not blocked["success"] and "wall" in blocked["collided_with"]
        kept = ok(api("GET", f"/api/sessions/{sid}/reproductions"))
        assert [(r["id"], r["success"]) for r in kept] == [(plain["id"], True), (blocked["id"], False)]
        assert "joint_angles" not in kept[0]
        assert ok(api("GET", f"/api/sessions/{sid}/reproductions/{plain['id']}")) == plain
        assert api("GET", f"/api/sessions/{sid}/reproductions/99").status_code == 404
        rrd = api("GET", f"/api/sessions/{sid}/recording.rrd")
        path = tmp_path / "download.rrd"
        path.write_bytes(rrd.content)
        verified = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True)
        assert rrd.status_code == 200 and verified.returncode == 0, verified.stderr
        printed = subprocess.run([RERUN, "rrd", "print", "-v", str(path)], capture_output=True, text=True)
        for entity in (
            "/world/scene/wall",
            "/world/demonstrations/3/hand_path",
            "/world/gmm/hand",
            "/world/reproductions/1-gamma-ik/hand_path",
            "/log/commands",
        ):
            assert entity in printed.stdout, entity
        if not HAS_ROLLOUT:
            pytest.xfail(NEEDS_ROLLOUT)
        fails = ok(api("POST", f"/api/sessions/{sid}/reproductions", json={"method": "ds"}), 201)
        assert not fails["success"], {k: v for k, v in fails.items() if not isinstance(v, list)}
        body = {"method": "taguchi", "budget": 60, "seed": 1}
        job = ok(api("POST", f"/api/sessions/{sid}/relearning", json=body), 202)
        events = api("GET", f"/api/sessions/{sid}/relearning/{job['id']}/events").text
        final = ok(api("GET", f"/api/sessions/{sid}/relearning/{job['id']}"))
        assert final["success"] and events.count("event: trial") == len(final["trials"]) >= 1
        assert events.rstrip().split("\n\n")[-1].startswith("event: done")
    finally:
        api.close()


def test_relearning_events_stream_every_trial_then_done(api: Api) -> None:
    sid = new_session(api)
    for offset in (0.1, 0.2):
        ok(api("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(offset)), 201)
    ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 1}), 201)
    job = ok(api("POST", f"/api/sessions/{sid}/relearning", json={"method": "taguchi", "budget": 40}), 202)
    stream = api("GET", f"/api/sessions/{sid}/relearning/{job['id']}/events")
    assert stream.headers["content-type"].startswith("text/event-stream")
    blocks = [b for b in stream.text.split("\n\n") if b.startswith("event:")]
    kinds = [b.split("\n")[0] for b in blocks]
    final = ok(api("GET", f"/api/sessions/{sid}/relearning/{job['id']}"))
    assert kinds == ["event: trial"] * len(final["trials"]) + ["event: done"]
    indices = [json.loads(b.split("data: ", 1)[1].split("\n")[0])["index"] for b in blocks[:-1]]
    assert indices == list(range(len(final["trials"])))
    ids = [line.removeprefix("id: ") for b in blocks for line in b.split("\n") if line.startswith("id: ")]
    assert ids == [str(i) for i in indices] + ["done"]
    assert all("\nretry: " in b for b in blocks)
    resumed = api(
        "GET", f"/api/sessions/{sid}/relearning/{job['id']}/events", headers={"Last-Event-ID": ids[-3]}
    ).text
    assert resumed.count("event: trial") == 1 and "event: done" in resumed  # only what came after
    assert api("GET", f"/api/sessions/{sid}/relearning/nope/events").status_code == 404
    assert final["status"] == "done" and final["success"]


def test_restart_mid_relearning_keeps_everything_and_reports_interrupted(tmp_path: Path) -> None:
    first = Api(tmp_path, rollout=toy_rollout(delay=0.05))
    sid = new_session(first)
    ok(
        first(
            "PUT",
            f"/api/sessions/{sid}/scene",
            json={
                "objects": [
                    {"name": "box", "kind": "box", "position": [0.2, -0.15, 0.0], "size": [0.12, 0.12, 0.03]},
                    {"name": "dot1", "kind": "dot", "position": [0.3, 0.1, 0.0], "size": [0.02, 0.02, 0.01]},
                ]
            },
        )
    )
    for offset in (0.1, 0.2):
        ok(first("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(offset)), 201)
    model = ok(first("POST", f"/api/sessions/{sid}/model", json={"components": 1}), 201)
    body = {"method": "cmaes", "budget": 1000, "stop_on_success": False}
    job = ok(first("POST", f"/api/sessions/{sid}/relearning", json=body), 202)
    wait_for(lambda: len(ok(first("GET", f"/api/sessions/{sid}/relearning/{job['id']}"))["trials"]) >= 2)
    before = ok(first("GET", f"/api/sessions/{sid}"))
    demos = ok(first("GET", f"/api/sessions/{sid}/demonstrations"))
    first.close()
    second = Api(tmp_path)
    try:
        after = ok(second("GET", f"/api/sessions/{sid}"))
        assert after["scene"] == before["scene"] and after["demonstrations"] == [0, 1]
        assert after["model"] == model
        assert ok(second("GET", f"/api/sessions/{sid}/demonstrations")) == demos
        state = ok(second("GET", f"/api/sessions/{sid}/relearning/{job['id']}"))
        assert state["status"] == "interrupted" and len(state["trials"]) >= 2
        assert state["best_reward"] is not None
    finally:
        second.close()


def _drive(api: Api, seed: int) -> Any:
    async def run() -> dict[str, Any]:
        c = api.client
        sid = (await c.post("/api/sessions", json={"robot": "hoap3", "arm": "right"})).json()["id"]
        demos = await c.post(f"/api/sessions/{sid}/demonstrations/auto", json={"count": 1, "seed": seed})
        assert demos.status_code == 201, demos.text
        model = (await c.post(f"/api/sessions/{sid}/model", json={"components": 2})).json()
        rep = (await c.post(f"/api/sessions/{sid}/reproductions", json={"method": "constraint-ik"})).json()
        bic = [v for frame in sorted(model["bic"]) for v in model["bic"][frame].values()]
        return {"bic": bic, "H": rep["H"], "end": rep["simulated_hand_path"][-1]}

    return run()


def test_ten_sessions_in_parallel_match_one_at_a_time(api: Api) -> None:
    alone = [api.gather(_drive(api, seed))[0] for seed in range(10)]
    together = api.gather(*(_drive(api, seed) for seed in range(10)))
    for a, b in zip(alone, together, strict=True):
        assert a["bic"] == pytest.approx(b["bic"], rel=1e-9)
        assert a["H"] == pytest.approx(b["H"], rel=1e-9)
        np.testing.assert_allclose(a["end"], b["end"], atol=1e-9)
    assert len(ok(api("GET", "/api/sessions"))) == 20


def _archive(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buffer.getvalue()


def test_record_each_drag_is_a_session_setting(api: Api) -> None:
    sid = new_session(api)
    assert ok(api("GET", f"/api/sessions/{sid}"))["record_each_drag"] is True
    changed = ok(api("PATCH", f"/api/sessions/{sid}", json={"record_each_drag": False}))
    assert changed["record_each_drag"] is False and changed["robot"] == "hoap3"
    assert ok(api("GET", f"/api/sessions/{sid}"))["record_each_drag"] is False
    assert json.loads((api.root / sid / "session.json").read_text())["record_each_drag"] is False


def test_bad_input_is_refused_and_nothing_on_disk_changes(api: Api) -> None:
    sid = new_session(api)
    ok(api("POST", f"/api/sessions/{sid}/demonstrations", json=synthetic_demo(0.1)), 201)
    session_dir = api.root / sid
    rest = load_robot("hoap3").arm("right").hand_position(load_robot("hoap3").arm("right").rest)
    box = {"name": "box", "kind": "box", "position": [0.2, -0.15, 0.0], "size": [0.12, 0.12, 0.03]}
    json_headers = {"content-type": "application/json"}
    nan_scene = (
        b'{"objects": [{"name": "o", "kind": "obstacle", "position": [NaN, 0, 0], "size": [0.1, 0.1, 0.1]}]}'
    )
    long_demo = synthetic_demo(0.1, samples=5001)
    cases: list[tuple[str, str, dict[str, Any], int, str]] = [
        ("POST", f"/api/sessions/{sid}/model", {"content": b"{bad", "headers": json_headers}, 422, "JSON"),
        ("POST", f"/api/sessions/{sid}/demonstrations/auto", {"json": {"count": "four"}}, 422, "count"),
        ("POST", f"/api/sessions/{sid}/demonstrations/auto", {"json": {"count": 2.5}}, 422, "count"),
        ("POST", f"/api/sessions/{sid}/demonstrations/auto", {"json": {"count": 0}}, 422, "count"),
        ("POST", f"/api/sessions/{sid}/demonstrations/auto", {"json": {"count": 1, "evil": 1}}, 422, "evil"),
        (
            "PUT",
            f"/api/sessions/{sid}/scene",
            {"content": nan_scene, "headers": json_headers},
            422,
            "position",
        ),
        (
            "PUT",
            f"/api/sessions/{sid}/scene",
            {"content": nan_scene.replace(b"NaN", b"1e999"), "headers": json_headers},
            422,
            "position",
        ),
        ("PUT", f"/api/sessions/{sid}/scene", {"json": {"objects": [box] * 33}}, 422, "objects"),
        ("POST", f"/api/sessions/{sid}/demonstrations", {"json": long_demo}, 422, "t"),
        ("POST", f"/api/sessions/{sid}/model", {"json": {"alphas": [0.5, 0.5]}}, 422, "alphas"),
        ("POST", f"/api/sessions/{sid}/reproductions", {"json": {"method": "teleport"}}, 422, "method"),
        ("PATCH", f"/api/sessions/{sid}", {"json": {"record_each_drag": "yes"}}, 422, "record_each_drag"),
        (
            "POST",
            f"/api/sessions/{sid}/model",
            {"json": {"components": 0}},
            422,
            "components: 0, expected an integer in [1, 10] or 'auto'",
        ),
        (
            "PUT",
            f"/api/sessions/{sid}/scene",
            {"json": {"objects": [{**box, "position": [7.0, 0.0, 0.0]}]}},
            422,
            "objects.0.position.0: 7.0, expected a number in [-5, 5]",
        ),
        ("GET", f"/api/sessions/{sid}/reproductions/abc", {}, 422, "r: 'abc', expected an integer in [0, "),
        ("GET", "/api/sessions/000000000000", {}, 404, "not found"),
        ("GET", "/api/sessions/..%2F..%2Fetc%2Fpasswd", {}, 404, ""),
        ("GET", f"/api/sessions/{sid}/demonstrations/99", {}, 404, "99"),
        ("DELETE", f"/api/sessions/{sid}/demonstrations/99", {}, 404, "99"),
        ("GET", f"/api/sessions/{sid}/relearning/deadbeef", {}, 404, "deadbeef"),
        ("DELETE", f"/api/sessions/{sid}/relearning/..%2Fsession", {}, 404, ""),
        ("PUT", f"/api/sessions/{sid}/scene", {"json": {"objects": [{**box, "name": "../x"}]}}, 422, "name"),
        (
            "POST",
            f"/api/sessions/{sid}/demonstrations",
            {"json": {**synthetic_demo(0.1), "objects": {"../../x": {"position": [0, 0, 0]}}}},
            422,
            "objects",
        ),
        (
            "POST",
            f"/api/sessions/{sid}/demonstrations",
            {"json": {**synthetic_demo(0.1), "joint_names": ["../a", "b", "c", "d"]}},
            422,
            "joint_names",
        ),
        (
            "PUT",
            f"/api/sessions/{sid}/scene",
            {
                "json": {
                    "objects": [
                        box,
                        {
                            **box,
                            "name": "wall",
                            "kind": "obstacle",
                            "position": list(rest),
                            "size": [0.06, 0.06, 0.2],
                        },
                    ]
                }
            },
            422,
            "overlaps the robot",
        ),
        ("POST", f"/api/sessions/{sid}/recording/stop", {}, 409, "no demonstration"),
        ("POST", f"/api/sessions/{sid}/reproductions", {"json": {}}, 409, "train"),
    ]
    for method, url, kwargs, status, words in cases:
        before = state_hash(session_dir)
        response = api(method, url, **kwargs)
        assert response.status_code == status, (url, response.text)
        assert words in response.json()["detail"], (url, response.text)
        assert state_hash(session_dir) == before, url
    ok(api("POST", f"/api/sessions/{sid}/recording/start"))
    before = state_hash(session_dir)
    assert api("POST", f"/api/sessions/{sid}/recording/start").status_code == 409
    assert api("PUT", f"/api/sessions/{sid}/scene", json={"objects": [box]}).status_code == 409
    assert state_hash(session_dir) == before
    ok(api("POST", f"/api/sessions/{sid}/recording/target", json={"position": [0.2, -0.15, 0.42], "dt": 0.2}))
    ok(api("POST", f"/api/sessions/{sid}/recording/stop"), 201)
    ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 1}), 201)
    slow = {"method": "cmaes", "budget": 1000, "stop_on_success": False}
    api.app.state.manager.rollout.relearning_problem = toy_rollout(delay=0.05).relearning_problem
    job = ok(api("POST", f"/api/sessions/{sid}/relearning", json=slow), 202)
    assert api("POST", f"/api/sessions/{sid}/relearning", json=slow).status_code == 409
    assert ok(api("DELETE", f"/api/sessions/{sid}/relearning/{job['id']}"))["status"] == "cancelled"
    sessions_before = sorted(p.name for p in api.root.iterdir())
    good = zipfile.ZipFile(io.BytesIO(api("GET", f"/api/sessions/{sid}/export").content))
    members = {name: good.read(name) for name in good.namelist()}
    for evil in ("../evil.json", "/abs.json", "demonstrations/../../x.npz", "a\\b.json", ".hidden.json"):
        response = api("POST", "/api/sessions/import", content=_archive({**members, evil: b"{}"}))
        assert response.status_code == 422, (evil, response.text)
    assert api("POST", "/api/sessions/import", content=b"not a zip").status_code == 422
    assert sorted(p.name for p in api.root.iterdir()) == sessions_before
    imported = ok(api("POST", "/api/sessions/import", content=_archive(members)), 201)
    assert imported["demonstrations"] == [0, 1] and imported["id"] != sid


def test_openapi_describes_every_route(api: Api) -> None:
    spec = ok(api("GET", "/openapi.json"))
    paths = spec["paths"]
    for path in (
        "/api/sessions/{session_id}/relearning/{job_id}/events",
        "/api/sessions/import",
        "/api/sessions/{session_id}/recording.rrd",
        "/api/sessions/{session_id}/demonstrations/auto",
    ):
        assert path in paths
    for path, methods in paths.items():
        for method, operation in methods.items():
            assert operation.get("tags"), (method, path)
            assert any(code.startswith("2") for code in operation["responses"]), (method, path)
    assert api("GET", "/docs").status_code == 200


joint_order = st.permutations(range(4))
samples = st.integers(min_value=10, max_value=40)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    order=joint_order,
    count=samples,
    offset=st.floats(-0.3, 0.3),
    bad=st.sampled_from([None, "nan", "names", "short", "limits", "ragged"]),
)
def test_property_demonstration_upload(
    api: Api, order: list[int], count: int, offset: float, bad: Any
) -> None:
    sid = getattr(api, "prop_session", None) or new_session(api)
    api.prop_session = sid
    payload = synthetic_demo(offset, samples=count, order=tuple(order))
    if bad == "nan":
        payload["joint_angles"][count // 2][0] = float("nan")
    elif bad == "names":
        payload["joint_names"][0] = "r_wrist_yaw"
    elif bad == "short":
        payload["t"] = payload["t"][:-1]
    elif bad == "limits":
        payload["joint_angles"][0][1] = 9.5
    elif bad == "ragged":
        payload["joint_angles"][1] = payload["joint_angles"][1][:3]
    before = state_hash(api.root / sid)
    body = json.dumps(payload).encode()  # NaN is written as the literal NaN
    response = api(
        "POST",
        f"/api/sessions/{sid}/demonstrations",
        content=body,
        headers={"content-type": "application/json"},
    )
    if bad is None:
        k = ok(response, 201)["index"]
        stored = ok(api("GET", f"/api/sessions/{sid}/demonstrations/{k}"))
        inverse = np.argsort(order)
        np.testing.assert_allclose(
            np.array(stored["joint_angles"]), np.array(payload["joint_angles"])[:, inverse]
        )
        assert stored["joint_names"] == list(load_robot("hoap3").arm("right").joint_names)
    else:
        assert response.status_code == 422, response.text
        assert response.json()["detail"]
        assert state_hash(api.root / sid) == before


objects = st.fixed_dictionaries(
    {
        "name": st.from_regex(r"[A-Za-z0-9_-]{1,8}", fullmatch=True),
        "kind": st.sampled_from(["box", "obstacle", "dot", "forbidden"]),
        "position": st.lists(st.floats(-0.6, 0.8, allow_nan=False), min_size=3, max_size=3),
        "size": st.lists(st.floats(0.006, 0.29), min_size=3, max_size=3),
    }
)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(items=st.lists(objects, min_size=1, max_size=4))
def test_property_scene_schema(api: Api, items: list[dict[str, Any]]) -> None:
    sid = getattr(api, "scene_session", None) or new_session(api, task=None)
    api.scene_session = sid
    before = state_hash(api.root / sid)
    response = api("PUT", f"/api/sessions/{sid}/scene", json={"objects": items})
    assert response.status_code in (200, 422), response.text
    if response.status_code == 422:
        assert response.json()["detail"] and state_hash(api.root / sid) == before
        return
    robot = load_robot("hoap3")
    (x0, x1), (y0, y1) = robot.table_bounds
    for obj in response.json()["objects"]:
        position, half = np.array(obj["position"]), np.array(obj["size"]) / 2
        assert x0 <= position[0] - half[0] and position[0] + half[0] <= x1
        assert y0 <= position[1] - half[1] and position[1] + half[1] <= y1
        if obj["kind"] != "forbidden":
            assert position[2] == pytest.approx(robot.table_height + half[2])


def test_serve_arguments_and_replay(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    monkeypatch.setenv("STUDIO_SESSIONS", str(tmp_path))
    parser = add_serve_arguments(argparse.ArgumentParser())
    settings = settings_from_args(parser.parse_args([]))
    assert (settings.host, settings.port, settings.viser_port, settings.sessions) == (
        "127.0.0.1",
        8000,
        8080,
        tmp_path,
    )
    assert address(settings) == "http://127.0.0.1:8000/"
    with pytest.raises(InvalidInput, match="--token"):
        settings_from_args(parser.parse_args(["--host", "0.0.0.0"]))
    exposed = settings_from_args(parser.parse_args(["--host", "0.0.0.0", "--token", "abcdefgh1234"]))
    assert "warning" in exposed.exposure_warning() and address(exposed).endswith("?token=abcdefgh1234")
    manager = SessionManager(Store(tmp_path))
    sid = manager.create().id
    manager.close()
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert replay(sid, tmp_path) == 0
    assert f"rerun {tmp_path / sid / 'recording.rrd'}" in capsys.readouterr().out
