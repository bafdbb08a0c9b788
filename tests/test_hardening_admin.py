"""The administrator's view (issue 12): a credential of its own, every session listed, deleting one frees
it, the server's health; a student's token or owner key is not an admin credential."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from test_hardening_api import App
from test_session import synthetic_demo

from studio.api.security import Settings
from studio.exceptions import InvalidInput

TOKEN = "classroom-token-42"
ADMIN = "admin-credential-7f3a9c"
AUTH = {"authorization": f"Bearer {TOKEN}"}
AS_ADMIN = {**AUTH, "x-admin-token": ADMIN}


@pytest.fixture
def school(tmp_path: Path) -> Iterator[App]:
    app = App(Settings(sessions=tmp_path, viser_port=0, token=TOKEN, admin_token=ADMIN))
    yield app
    app.close()


def test_only_the_admin_token_opens_the_admin_view(school: App) -> None:
    alice = school("POST", "/api/sessions", json={}, headers=AUTH).json()
    as_alice = {**AUTH, "x-owner-key": alice["owner_key"]}
    not_admin = (
        AUTH,  # the token every student holds
        as_alice,  # a student's owner key
        {**AUTH, "x-admin-token": TOKEN},
        {**as_alice, "x-admin-token": alice["owner_key"]},
        {**AUTH, "x-admin-token": ADMIN[:-1]},
    )
    for headers in not_admin:
        for method, url in (
            ("GET", "/api/admin/sessions"),
            ("GET", "/api/admin/health"),
            ("DELETE", f"/api/admin/sessions/{alice['id']}"),
        ):
            answer = school(method, url, headers=headers)
            assert answer.status_code == 403 and "X-Admin-Token" in answer.json()["detail"], (headers, url)
    assert school("GET", f"/api/admin/sessions?x-admin-token={ADMIN}", headers=AUTH).status_code == 403
    assert school("GET", "/api/admin/sessions", headers={"x-admin-token": ADMIN}).status_code == 401
    assert school("GET", f"/api/sessions/{alice['id']}", headers=as_alice).status_code == 200  # not deleted


def test_the_admin_lists_every_session_and_deletes_one(school: App) -> None:
    alice = school("POST", "/api/sessions", json={}, headers=AUTH).json()
    bob = school("POST", "/api/sessions", json={}, headers=AUTH).json()
    as_alice = {**AUTH, "x-owner-key": alice["owner_key"]}
    for offset in (0.1, 0.2):
        demo = school(
            "POST",
            f"/api/sessions/{alice['id']}/demonstrations",
            json=synthetic_demo(offset),
            headers=as_alice,
        )
        assert demo.status_code == 201
    rows = school("GET", "/api/admin/sessions", headers=AS_ADMIN).json()
    assert [r["id"] for r in rows] == [alice["id"], bob["id"]]
    by_id = {r["id"]: r for r in rows}
    assert by_id[alice["id"]]["demonstrations"] == 2 and by_id[bob["id"]]["demonstrations"] == 0
    assert by_id[alice["id"]]["owner"] != by_id[bob["id"]]["owner"] and len(by_id[bob["id"]]["owner"]) == 8
    assert by_id[alice["id"]]["bytes"] > by_id[bob["id"]]["bytes"] > 0
    assert all(r["damaged"] is None and r["last_used"] > 0 and r["open"] for r in rows)
    health = school("GET", "/api/admin/health", headers=AS_ADMIN).json()
    assert health["sessions"] == 2 and health["open_sessions"] == 2 and health["damaged_sessions"] == 0
    assert health["threads"] >= 1 and health["rss_bytes"] > 10 << 20 and health["fds"] > 0
    manager = school.app.state.manager
    folder = manager.store.root / alice["id"]
    assert school("DELETE", f"/api/admin/sessions/{alice['id']}", headers=AS_ADMIN).status_code == 204
    assert not folder.exists() and alice["id"] not in manager.ids()
    assert school("GET", f"/api/sessions/{alice['id']}", headers=as_alice).status_code == 404
    assert school("DELETE", f"/api/admin/sessions/{alice['id']}", headers=AS_ADMIN).status_code == 404
    after = school("GET", "/api/admin/health", headers=AS_ADMIN).json()
    assert after["sessions"] == 1 and after["open_sessions"] == 1
    page = school("GET", "/admin", headers=AUTH)
    assert page.status_code == 200 and "x-admin-token" in page.text and ADMIN not in page.text


def test_the_admin_view_is_shut_without_an_admin_token(tmp_path: Path) -> None:
    app = App(Settings(sessions=tmp_path, viser_port=0))
    try:
        answer = app("GET", "/api/admin/sessions", headers={"x-admin-token": "anything-at-all-here"})
        assert answer.status_code == 403 and "STUDIO_ADMIN_TOKEN" in answer.json()["detail"]
    finally:
        app.close()


@pytest.mark.parametrize("bad", ["short-admin", "has a space in it ok", TOKEN])
def test_the_admin_token_is_long_and_not_the_students_token(tmp_path: Path, bad: str) -> None:
    with pytest.raises(InvalidInput, match="admin_token") as error:
        Settings(sessions=tmp_path, token=TOKEN, admin_token=bad)
    assert error.value.field == "admin_token"
