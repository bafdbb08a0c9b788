"""Teach on Robota II, reproduce on HOAP-3 and HOAP-2: the correspondence problem (1.2, 3.4.1, 6.2).

Demonstrations are uploaded joint trajectories of Robota II's right arm (from a raised posture to over the
box); the session retargets them to the imitator, refits the task and reproduces on the imitator's arm.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.optimize import least_squares
from test_api import Api, ok
from test_ui_studio import manager, open_browser, session_of, studio, wait_for  # noqa: F401

from studio.arm.imitation import arm_reach
from studio.exceptions import InvalidInput
from studio.learn.correspondence import ROBOTA2_TO_HOAP_ARMS, joint_map, map_joints
from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.sim.robot import load_robot
from studio.store.folder import Store
from studio.tasks.teacher import GOAL_HEIGHT
from studio.ui.studio import StudioUI

RAISED = np.array([1.0, 0.6, 0.0, 0.8])
"""Robota II right arm: hand up and to the side of the box [rad]."""


def robota_demos(box: np.ndarray, count: int = 4, seed: int = 0, samples: int = 60) -> list[dict[str, Any]]:
    """Upload payloads: Robota II's right arm from near RAISED to over ``box``, each with its own detour."""
    arm = load_robot("robota2").arm("right")
    goal = np.array([box[0], box[1], box[2] + 0.015 + GOAL_HEIGHT])
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, samples)[:, None]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    out = []
    for _ in range(count):
        start = np.clip(RAISED + rng.normal(scale=0.08, size=4), arm.lower, arm.upper)
        end = least_squares(lambda q: arm.hand_position(q) - goal, start, bounds=(arm.lower, arm.upper)).x
        q = np.clip(start + blend * (end - start) + np.sin(np.pi * s) * rng.normal(scale=0.1, size=4),
                    arm.lower, arm.upper)  # fmt: skip
        out.append(
            {
                "t": np.linspace(0.0, 2.0, samples).tolist(),
                "joint_names": list(arm.joint_names),
                "joint_angles": q.tolist(),
                "objects": {"box": {"position": np.asarray(box).tolist()}},
            }
        )
    return out


@pytest.fixture
def session(tmp_path: Path) -> Iterator[Session]:
    sessions = SessionManager(Store(tmp_path), recording=False)
    s = sessions.create("robota2", "right", "box")
    for payload in robota_demos(s.scene["box"].position):
        s.upload_demonstration(payload)
    yield s
    sessions.close()


@pytest.mark.parametrize("side", ["right", "left"])
def test_mapped_mjcf_arms_point_the_hand_the_same_way(side: str) -> None:
    robota, rng = load_robot("robota2").arm(side), np.random.default_rng(3)
    q = rng.uniform(robota.lower, robota.upper, size=(40, 4))
    q[:, 3] = 0.0  # straight elbow: the segment lengths differ, the directions must not
    for name in ("hoap3", "hoap2"):
        hoap = load_robot(name).arm(side)
        mapped = map_joints(q, joint_map("robota2", name, side), np.full(4, -9.0), np.full(4, 9.0))
        for demo, imit in zip(q, mapped, strict=True):
            a = (robota.hand_position(demo) - robota.shoulder) / arm_reach(robota)
            b = (hoap.hand_position(imit) - hoap.shoulder) / arm_reach(hoap)
            np.testing.assert_allclose(a, b, atol=1e-9)
    back = joint_map("hoap3", "robota2", side)
    wide = np.full(4, 9.0)
    np.testing.assert_allclose(map_joints(map_joints(q, ROBOTA2_TO_HOAP_ARMS[side], -wide, wide), back,
                                          -wide, wide), q, atol=1e-12)  # fmt: skip
    assert joint_map("hoap3", "hoap2", side).sign == (1.0,) * 4 == joint_map("hoap2", "hoap3", side).sign
    with pytest.raises(InvalidInput, match="imitator"):
        joint_map("robota2", "asimo", side)


def test_robota_demonstrations_reproduced_on_hoap3_and_hoap2(session: Session) -> None:
    session.train(components=2, alphas=(1 / 3, 1 / 3, 1 / 3))
    ends = {}
    for imitator in ("hoap3", "hoap2"):
        arm = load_robot(imitator).arm("right")
        for method in ("gamma-ik", "constraint-ik"):
            r = session.reproduce(method, None, imitator=imitator)
            assert r["robot"] == r["imitator"] == imitator and r["joint_names"] == list(arm.joint_names)
            assert set(r["H_per_frame"]) == {"joints", "hand", "object:box"}
            assert all(np.isfinite(h) and 0 <= h <= 1 for h in r["H_per_frame"].values())
            q = np.array(r["joint_angles"])
            assert np.all(q >= arm.lower - 1e-9) and np.all(q <= arm.upper + 1e-9)
            end = np.array(r["hand_path"][-1])
            assert np.linalg.norm(end - arm.shoulder) < arm_reach(arm)  # within the imitator's reach
            assert r["reached_distance"] < 0.03 and r["success"]  # over the box rescaled to its table
        ends[imitator] = np.linalg.norm(end - arm.shoulder)
        stored = session.store.load_array_bundle(session.id, f"reproductions/{r['id']}.npz")[1]
        assert stored["imitator"] == session.reproductions[-1]["imitator"] == imitator
    assert ends["hoap2"] < ends["hoap3"]  # HOAP-2's shorter arm (0.231 m vs 0.282 m)
    same = session.reproduce("gamma-ik", None, imitator="robota2")
    assert same["imitator"] is None and same["robot"] == "robota2"
    with pytest.raises(InvalidInput, match="gamma-ik") as refused:
        session.reproduce("potential-field", None, imitator="hoap3")
    assert refused.value.field == "imitator"
    with pytest.raises(InvalidInput, match="start.joint_angles"):  # the start is the imitator's arm's
        session.reproduce("gamma-ik", {"joint_angles": [0.0, 1.0, 0.0, 0.5]}, imitator="hoap3")


def test_the_alphas_decide_which_frame_the_imitator_honours(session: Session) -> None:
    costs = {}
    for name, alphas in {"posture": (0.8, 0.1, 0.1), "hand": (0.1, 0.8, 0.1)}.items():
        session.train(components=2, alphas=alphas)
        costs[name] = session.reproduce("gamma-ik", None, imitator="hoap3")["H_per_frame"]
    assert costs["posture"]["joints"] < costs["hand"]["joints"]
    assert costs["posture"]["hand"] > costs["hand"]["hand"]


def test_the_api_takes_an_imitator_and_rejects_an_unknown_one(tmp_path: Path) -> None:
    api = Api(tmp_path)
    try:
        sid = ok(api("POST", "/api/sessions", json={"robot": "robota2", "arm": "right"}), 201)["id"]
        box = ok(api("GET", f"/api/sessions/{sid}"))["scene"]["objects"][0]["position"]
        for payload in robota_demos(np.array(box)):
            ok(api("POST", f"/api/sessions/{sid}/demonstrations", json=payload), 201)
        ok(api("POST", f"/api/sessions/{sid}/model", json={"components": 2}), 201)
        url = f"/api/sessions/{sid}/reproductions"
        r = ok(api("POST", url, json={"method": "constraint-ik", "imitator": "hoap2"}), 201)
        assert r["robot"] == r["imitator"] == "hoap2" and np.isfinite(r["H_per_frame"]["hand"])
        bad = api("POST", url, json={"method": "gamma-ik", "imitator": "asimo"})
        assert bad.status_code == 422 and "imitator" in bad.text
        refused = api("POST", url, json={"method": "ds", "imitator": "hoap3"})
        assert refused.status_code == 422 and "imitator" in refused.text
        schema = ok(api("GET", "/openapi.json"))["components"]["schemas"]
        assert "imitator" in schema["ReproductionIn"]["properties"]
        assert "imitator" in schema["ReproductionPublic"]["properties"]
    finally:
        api.close()


def teach_robota_and_try_it_on_hoap3(browser, session) -> None:  # noqa: ANN001
    """In the studio: Robota II taught with :func:`robota_demos`, then Try it with HOAP-3 as the imitator."""
    browser.set_gui_value("Robot", "Robota II")
    wait_for(lambda: session.robot == "robota2")
    browser.wait_for_gui("Record")
    for payload in robota_demos(session.scene["box"].position):
        session.upload_demonstration(payload)
    session.train(components=2)
    browser.set_gui_value("Imitator robot", "HOAP-3")
    browser.click_button("Try it")  # whatever method is shown, HOAP-3 imitates with gamma-IK
    wait_for(lambda: len(session.reproductions) == 1, timeout=30.0)


def test_the_studio_imitator_dropdown_reproduces_on_hoap3(studio: StudioUI) -> None:  # noqa: F811
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        teach_robota_and_try_it_on_hoap3(browser, session)
        assert session.reproductions[0]["robot"] == "hoap3"
        assert session.reproductions[0]["method"] == "gamma-ik"
        browser.wait_until(
            lambda: any("HOAP-3 imitated" in str(e.get("_markdown")) for e in browser.gui.values()),
            timeout=10.0,
        )
        text = next(
            str(e["_markdown"]) for e in browser.gui.values() if "HOAP-3 imitated" in str(e.get("_markdown"))
        )
        assert "the arm's posture" in text and "the hand's path" in text
