"""The studio shows the BIC curve (issue 14, point 4): the model summary carries, per frame, the BIC of each
K tried and the K chosen, through the API and into the Learn tab's chart."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_api import Api, new_session, ok
from test_ui_studio import manager, open_browser, session_of, studio, wait_for  # noqa: F401

from studio.ui.bic_chart import TITLE, bic_series
from studio.ui.studio import StudioUI


@pytest.fixture(scope="module")
def box_model(tmp_path_factory: pytest.TempPathFactory):
    api = Api(Path(tmp_path_factory.mktemp("sessions")))
    sid = new_session(api, task="box")
    ok(api("POST", f"/api/sessions/{sid}/demonstrations/auto", json={"count": 4, "seed": 1}), 201)
    model = ok(api("POST", f"/api/sessions/{sid}/model", json={"components": "auto", "seed": 1}), 201)
    yield api, sid, model
    api.close()


def test_the_api_summary_has_one_bic_per_k_tried_with_its_minimum_at_the_chosen_k(box_model) -> None:
    api, sid, model = box_model
    curves = model["bic_curve"]
    assert set(curves) == set(model["components"]) == {"joints", "hand", "object:box"}
    for frame, curve in curves.items():
        assert curve["k"] == list(range(1, len(curve["k"]) + 1)) and len(curve["k"]) >= 5  # 1..K_max
        assert len(curve["bic"]) == len(curve["k"])
        best = curve["k"][int(np.argmin(curve["bic"]))]
        assert best == curve["chosen"] == model["components"][frame]
        assert best < curve["k"][-1]  # below the cap: the corrected BIC selects (K on 8: test_selection)
        assert curve["bic"] == pytest.approx([model["bic"][frame][str(k)] for k in curve["k"]])
    assert ok(api("GET", f"/api/sessions/{sid}"))["model"]["bic_curve"] == curves


def test_a_given_k_is_its_own_curve(box_model) -> None:
    api, sid, _ = box_model
    model = ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 3}), 201)
    assert all(c["k"] == [3] and c["chosen"] == 3 and len(c["bic"]) == 1 for c in model["bic_curve"].values())


def test_the_chart_is_each_frame_above_its_minimum_with_gaps_where_k_was_not_tried() -> None:
    data, series, title = bic_series(
        {"hand": {"k": [1, 2, 3], "bic": [50.0, 20.0, 30.0], "chosen": 2},
         "object:box": {"k": [2, 3, 4], "bic": [-5.0, -9.0, -1.0], "chosen": 3}}
    )  # fmt: skip
    np.testing.assert_array_equal(data[0], [1, 2, 3, 4])
    np.testing.assert_array_equal(data[1], [30.0, 0.0, 10.0, np.nan])
    np.testing.assert_array_equal(data[2], [np.nan, 4.0, 0.0, 8.0])
    assert [s["label"] for s in series] == ["K", "hand path", "hand to box"]
    assert title.endswith("K = hand path 2, hand to box 3")


def test_the_learn_tab_draws_the_bic_chart_after_teach(studio: StudioUI) -> None:  # noqa: F811
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        session.auto_demonstrate(4, seed=1)
        browser.click_button("Teach")  # "Model detail" is auto by default
        wait_for(lambda: session.model is not None, timeout=180.0)

        def chart() -> dict | None:
            found = [e for e in browser.gui.values() if str(e.get("title")).startswith(TITLE)]
            return found[0] if found and found[0].get("visible") else None

        browser.wait_until(lambda: chart() is not None, timeout=60.0)
        shown, curves = chart(), session.model_info["bic_curve"]
        assert len(shown["data"]) == 1 + len(curves) and len(shown["data"][0]) == max(
            len(c["k"]) for c in curves.values()
        )
        for line, (frame, curve) in zip(shown["data"][1:], curves.items(), strict=True):
            assert line[curve["chosen"] - 1] == 0.0, frame  # each curve touches 0 at the K chosen
        assert all(f"{c['chosen']}" in shown["title"] for c in curves.values())
