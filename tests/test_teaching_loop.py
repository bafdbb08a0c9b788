"""The teaching loop through the HTTP API (issue 16): the six tasks in sessions, each demonstration checked,
practice that is kept, alphas that act without retraining, and a robot switch that keeps every
demonstration. The real app, the real rollouts and the real store in tmp_path."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_api import OBSTACLE, Api, new_session, ok
from test_session import synthetic_demo

from studio.session.checks import contact_words, start_refusal
from studio.sim.robot import load_robot
from studio.tasks import box
from studio.tasks.lessons import LESSONS


@pytest.fixture
def api(tmp_path: Path) -> Iterator[Api]:
    client = Api(tmp_path)
    yield client
    client.close()


def url(sid: str, path: str = "") -> str:
    return f"/api/sessions/{sid}{path}"


def reproduce(api: Api, sid: str, method: str, **body: Any) -> dict[str, Any]:
    return ok(api("POST", url(sid, "/reproductions"), json={"method": method, **body}), 201)


@pytest.mark.parametrize("task", list(LESSONS))
def test_each_task_shows_trains_and_reproduces_with_success(api: Api, task: str) -> None:
    lesson = LESSONS[task]
    sid = new_session(api, task=task)
    summary = ok(api("GET", url(sid)))
    assert summary["lesson"]["title"] == lesson.title and summary["lesson"]["teach"] == lesson.teach
    demos = ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 3, "seed": 1}), 201)
    assert [d["check"]["reached"] for d in demos] == [True] * 3 and all(d["used"] for d in demos)
    model = ok(api("POST", url(sid, "/model"), json={"components": lesson.components}), 201)
    assert model["n_demonstrations"] == 3 and model["teaching"] == "own"
    if task == "box":  # the thesis's obstacle between the hand and the box (4.6), gone round by 5.1's field
        wall = next(o for o in box.default_scene("hoap3", "right") if o.kind == "obstacle").to_dict()
        ok(api("PUT", url(sid, "/scene"), json={"objects": [*summary["scene"]["objects"], wall]}))
    result = reproduce(api, sid, lesson.method)
    assert result["success"], {k: v for k, v in result.items() if not isinstance(v, list)}
    assert ok(api("GET", url(sid)))["method"] == lesson.method


def test_tasks_list_their_lessons_and_variants_move_the_scene(api: Api) -> None:
    tasks = {t["name"]: t for t in ok(api("GET", "/api/tasks"))}
    assert set(tasks) == {"box", "chess", "sugar", "bucket", "stirring", "dots"}
    assert all(t["title"] and t["teach"] for t in tasks.values())
    assert tasks["stirring"]["variants"] == ["A", "B", "C", "D"]
    sid = new_session(api, task="stirring")
    pans = {}
    for location in ("A", "B"):
        summary = ok(api("PATCH", url(sid), json={"variant": location}))
        pans[location] = summary["scene"]["objects"][0]["position"]
        assert summary["variant"] == location
    assert pans["B"][1] == pytest.approx(-0.07) and pans["A"][1] == pytest.approx(-0.13)
    refused = api("PATCH", url(sid), json={"variant": "E"})
    assert refused.status_code == 422 and "variant" in refused.json()["detail"]
    dots = new_session(api, task="dots")
    across = ok(api("GET", url(dots)))["scene"]["objects"][0]["position"][1]
    same = ok(api("PATCH", url(dots), json={"variant": "ipsilateral"}))["scene"]["objects"][0]["position"][1]
    assert across > 0 > same  # the right arm reaches across the body (y > 0) or on its own side (y < 0)


def test_a_demonstration_that_misses_is_left_out_unless_kept_and_a_deletion_is_undone(api: Api) -> None:
    sid = new_session(api, task="box")
    ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 2, "seed": 1}), 201)
    missed = ok(api("POST", url(sid, "/demonstrations"), json={**synthetic_demo(0.1), "keep": None}), 201)
    assert missed["check"]["reached"] is False and not missed["used"]
    assert missed["check"]["duration"] == pytest.approx(2.0) and missed["check"]["speed_peaks"] >= 1
    listed = ok(api("GET", url(sid, "/demonstrations")))
    assert [(d["index"], d["check"]["reached"], d["used"]) for d in listed] == [
        (0, True, True), (1, True, True), (2, False, False)
    ]  # fmt: skip
    assert ok(api("POST", url(sid, "/model"), json={"components": 1}), 201)["demonstrations"] == [0, 1]
    kept = ok(api("PATCH", url(sid, "/demonstrations/2"), json={"keep": True}))
    assert kept["used"] and kept["check"]["keep"] is True
    assert ok(api("POST", url(sid, "/model"), json={"components": 1}), 201)["demonstrations"] == [0, 1, 2]
    assert api("DELETE", url(sid, "/demonstrations/0")).status_code == 204
    assert ok(api("GET", url(sid)))["deleted_demonstrations"] == [0]
    restored = ok(api("POST", url(sid, "/demonstrations/0/restore")))
    assert restored["index"] == 0 and restored["check"]["reached"] is True
    assert ok(api("GET", url(sid)))["demonstrations"] == [0, 1, 2]
    assert api("POST", url(sid, "/demonstrations/0/restore")).status_code == 404


def test_alphas_reweight_the_model_without_retraining(api: Api) -> None:
    sid = new_session(api, task="box")
    ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 4, "seed": 1}), 201)
    trained = ok(api("POST", url(sid, "/model"), json={"components": 3}), 201)
    gmms = api.root.joinpath(sid, "model.json").read_text()
    before = {m: reproduce(api, sid, m) for m in ("gamma-ik", "ds")}
    weighted = ok(api("PATCH", url(sid, "/model"), json={"alphas": [0.9, 0.05, 0.05]}))
    assert weighted["trained"] == trained["trained"] and weighted["components"] == trained["components"]
    assert weighted["alphas"]["joints"] == pytest.approx(0.9)
    after = {m: reproduce(api, sid, m) for m in ("gamma-ik", "ds")}
    moved = np.abs(np.subtract(after["gamma-ik"]["joint_angles"], before["gamma-ik"]["joint_angles"])).max()
    assert moved > 1e-3  # gamma-IK weighs the frames by the alphas (3.29) ...
    np.testing.assert_allclose(after["ds"]["joint_angles"], before["ds"]["joint_angles"])  # ... the DS not
    stored = api.root.joinpath(sid, "model.json").read_text()
    assert stored.split('"alphas"')[0] == gmms.split('"alphas"')[0]  # the GMMs were not refitted
    alphas = ok(api("GET", url(sid)))["alphas"]
    assert alphas["default_method"] == "gamma-ik" and "gamma-ik" in alphas["used_by"]
    assert "ds" in alphas["ignored_by"] and "ds" not in alphas["used_by"]
    refused = api("PATCH", url(sid, "/model"), json={"alphas": [0.0, 0.0, 0.0]})
    assert refused.status_code == 422 and "alphas" in refused.json()["detail"]


def test_switching_robot_keeps_the_demonstrations_and_replaces_the_scene(api: Api) -> None:
    sid = new_session(api, task="box")
    ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 3, "seed": 1}), 201)
    ok(
        api(
            "PUT",
            url(sid, "/scene"),
            json={"objects": [*ok(api("GET", url(sid, "/scene")))["objects"], OBSTACLE]},
        )
    )
    hoap2 = ok(api("PATCH", url(sid), json={"robot": "hoap2"}))
    assert hoap2["demonstrations"] == [0, 1, 2] and hoap2["teaching"]["mode"] == "imitation"
    assert hoap2["teaching"]["by_robot"] == {"hoap3/right": [0, 1, 2]}
    table = load_robot("hoap2").table_height
    for o in hoap2["scene"]["objects"]:  # every object stands on the new robot's table
        assert o["position"][2] - o["size"][2] / 2 == pytest.approx(table, abs=1e-6), o
    ok(api("PUT", url(sid, "/scene"), json={"objects": hoap2["scene"]["objects"][:1]}))
    assert ok(api("POST", url(sid, "/model"), json={"components": 3}), 201)["teaching"] == "imitation"
    assert reproduce(api, sid, "ds")["success"]  # hoap3's demonstrations, through the correspondence map
    own = ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 2, "seed": 5}), 201)
    assert [d["robot"] for d in own] == ["hoap2", "hoap2"]
    teaching = ok(api("GET", url(sid)))["teaching"]
    assert teaching["mode"] == "own" and teaching["trained_on"] == [3, 4]
    back = ok(api("PATCH", url(sid), json={"robot": "hoap3"}))
    assert back["teaching"]["trained_on"] == [0, 1, 2] and back["demonstrations"] == [0, 1, 2, 3, 4]
    ok(api("PUT", url(sid, "/scene"), json={"objects": [*back["scene"]["objects"], OBSTACLE]}))
    left = ok(api("PATCH", url(sid), json={"arm": "left"}))  # every right-arm demonstration, mirrored
    assert left["teaching"]["mode"] == "imitation" and left["teaching"]["trained_on"] == [0, 1, 2, 3, 4]
    sides = {o["name"]: o["position"][1] for o in left["scene"]["objects"]}
    assert sides == pytest.approx({"box": 0.1, "wall": 0.2})  # the table mirrored with the arm
    assert left["left_out_objects"] == []


def test_practice_is_kept_for_its_situation_and_across_a_reload(tmp_path: Path) -> None:
    api = Api(tmp_path)
    try:
        sid = new_session(api, task="box")
        ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 4, "seed": 1}), 201)
        ok(api("POST", url(sid, "/model"), json={"components": 3}), 201)
        table = [*ok(api("GET", url(sid, "/scene")))["objects"], OBSTACLE]
        ok(api("PUT", url(sid, "/scene"), json={"objects": table}))
        assert not reproduce(api, sid, "ds")["success"]
        job = ok(
            api("POST", url(sid, "/relearning"), json={"method": "taguchi", "budget": 60, "seed": 1}), 202
        )
        api("GET", url(sid, f"/relearning/{job['id']}/events"))  # returns when the job is done
        assert ok(api("GET", url(sid, f"/relearning/{job['id']}")))["success"]
        played = reproduce(api, sid, "ds")
        assert played["success"] and played["played"] == f"practised: taguchi, job {job['id']}"
        assert reproduce(api, sid, "gamma-ik")["played"] == "taught"
    finally:
        api.close()
    api = Api(tmp_path)  # a reload: the practice, its trials, the method and the comparison are back
    try:
        summary = ok(api("GET", url(sid)))
        assert summary["practice"]["applies"] and summary["practice"]["job"] == job["id"]
        assert summary["method"] == "gamma-ik" and summary["comparison"]["ds"]["success"]
        details = ok(api("GET", url(sid, "/practice")))
        assert len(details["trials"]) >= 1 and len(details["best_hand_path"]) > 10
        last = [t["index"] for t in details["trials"]][-8:]
        assert [p["index"] for p in details["trial_paths"]] == last
        assert all(len(p["hand_path"]) > 10 for p in details["trial_paths"])
        assert reproduce(api, sid, "ds")["success"]
        moved = [table[0], {**OBSTACLE, "position": [0.18, -0.21, 0.0]}]
        ok(api("PUT", url(sid, "/scene"), json={"objects": moved}))  # another situation: the taught DS
        again = reproduce(api, sid, "ds")
        assert again["played"] == "taught" and not again["success"]
        assert ok(api("GET", url(sid)))["practice"] is None
    finally:
        api.close()


def test_an_obstacle_at_the_start_is_said_plainly_and_the_studio_starts_clear_of_it(api: Api) -> None:
    sid = new_session(api, task="box")
    ok(api("POST", url(sid, "/demonstrations/auto"), json={"count": 3, "seed": 1}), 201)
    ok(api("POST", url(sid, "/model"), json={"components": 2}), 201)
    firsts = [ok(api("GET", url(sid, f"/demonstrations/{k}")))["joint_angles"][0] for k in range(3)]
    start = np.mean(firsts, axis=0)  # the DS's start (4.3): where the demonstrations start on average
    hand = load_robot("hoap3").arm("right").hand_position(start)
    wall = {"name": "wall", "kind": "obstacle", "position": hand.tolist(), "size": [0.06, 0.06, 0.28]}
    table = [*ok(api("GET", url(sid, "/scene")))["objects"], wall]
    ok(api("PUT", url(sid, "/scene"), json={"objects": table}))
    given = {"method": "ds", "start": {"joint_angles": start.tolist()}}
    refused = api("POST", url(sid, "/reproductions"), json=given)
    assert refused.status_code == 422 and refused.json()["field"] == "start"
    assert "the obstacle 'wall' is where the right hand starts: move it" in refused.json()["detail"]
    assert "collision" not in refused.json()["detail"]  # no MuJoCo geom names
    for method in ("ds", "gamma-ik"):  # no start given: the studio picks one clear of the wall
        reproduce(api, sid, method)
    job = ok(api("POST", url(sid, "/relearning"), json={"method": "taguchi", "budget": 2, "seed": 1}), 202)
    api("GET", url(sid, f"/relearning/{job['id']}/events"))
    assert ok(api("GET", url(sid, f"/relearning/{job['id']}")))["status"] != "failed"


def test_a_contact_is_said_in_the_learners_words() -> None:
    scene = box.default_scene("hoap3", "right")
    assert contact_words("r_hand_collision/object_obstacle_solid", scene) == (
        "the obstacle 'obstacle'",
        "right hand",
    )
    assert contact_words("r_forearm_collision/object_box_wall_nx", scene) == (
        "the box 'box'",
        "right forearm",
    )
    assert contact_words("r_forearm_collision/table_top", scene) == ("the table", "right forearm")
    refusal = str(start_refusal("r_hand_collision/chest_collision", scene))
    assert refusal.startswith(
        "start: the robot's chest is where the right hand starts: start elsewhere"
    )
