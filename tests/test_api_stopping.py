"""The stopping rule through the HTTP API, on the real box task with the README's wall (thesis 4.5.5, 4.35):
"threshold" runs Taguchi to R_t in whole iterations, "reached" may stop in the first one; the job reports
the trials to each rule."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_api import OBSTACLE, Api, new_session, ok

BUDGET = 700


@pytest.fixture(scope="module")
def box_session(tmp_path_factory: pytest.TempPathFactory):
    api = Api(Path(tmp_path_factory.mktemp("sessions")))
    sid = new_session(api, task="box")
    ok(api("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 8, "seed": 1}), 201)
    ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 3}), 201)
    box = ok(api("GET", f"/api/sessions/{sid}/scene"))["objects"][0]
    ok(api("PUT", f"/api/sessions/{sid}/scene", json={"objects": [box, OBSTACLE]}))
    yield api, sid
    api.close()


def _relearn(api: Api, sid: str, **body) -> dict:
    job = ok(
        api("POST", f"/api/sessions/{sid}/relearning", json={"method": "taguchi", "seed": 1, **body}), 202
    )
    api("GET", f"/api/sessions/{sid}/relearning/{job['id']}/events")  # until done
    return ok(api("GET", f"/api/sessions/{sid}/relearning/{job['id']}"))


def test_taguchi_to_the_threshold_needs_more_than_50_trials_and_reaches_r_t(box_session) -> None:
    api, sid = box_session
    final = _relearn(api, sid, budget=BUDGET, stop="threshold", threshold=-35.0)
    assert final["status"] == "done" and final["reason"] == "reward threshold", final["reason"]
    assert final["stop"] == "threshold" and final["threshold"] == -35.0
    assert final["trials_to_threshold"] > 50 and final["best_reward"] > -35.0
    assert not final["trials"][0]["success"]  # the wall blocks the plain DS
    assert final["trials_to_reached"] <= final["trials_to_threshold"] <= len(final["trials"])
    assert final["trials_to_convergence"] is None


def test_reached_may_stop_early_and_the_threshold_defaults_to_the_tasks(box_session) -> None:
    api, sid = box_session
    final = _relearn(api, sid, budget=BUDGET, stop="reached")
    assert final["reason"] == "success" and final["success"]
    assert final["threshold"] == -35.0  # the box task's R_t
    assert final["trials_to_reached"] <= len(final["trials"]) < 200
    assert final["trials_to_threshold"] is None or final["trials_to_threshold"] >= final["trials_to_reached"]


def test_a_bad_stop_is_refused(box_session) -> None:
    api, sid = box_session
    response = api("POST", f"/api/sessions/{sid}/relearning", json={"stop": "never"})
    assert response.status_code == 422 and "stop" in response.text
