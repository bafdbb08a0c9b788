"""The pure parts of teaching by hand and of the readable scene: where a drag pulls the hand, why the hand
stopped short, the demonstration verdicts, the camera framing and the trials drawn."""

from __future__ import annotations

import numpy as np
import pytest

from studio.demos.demonstration import Demonstration
from studio.sim.drag import FOLLOW_TOLERANCE, Follow, why_short
from studio.sim.scene import Scene, SceneObject
from studio.sim.world import World
from studio.tasks import get_task
from studio.ui.camera import VIEWS, above_table, frame_points
from studio.ui.overlays import shown_trials
from studio.ui.pointer import DROP_HEIGHT, TABLE_CLEARANCE, hand_target, over_box, slide_on_table
from studio.ui.verdict import judge, speed_peaks
from studio.ui.wording import follow_words, result_words, touched_words

BOX = SceneObject("box", "box", [0.18, -0.10, 0.215], [0.12, 0.12, 0.03])
SCENE = Scene((BOX,))


def test_the_hand_follows_the_cursor_and_drops_over_the_box_opening() -> None:
    camera, grabbed, hand = (
        np.array([1.0, -0.5, 0.8]),
        np.array([0.25, -0.1, 0.43]),
        np.array([0.25, -0.1, 0.42]),
    )  # noqa: E501
    cursor = grabbed + [0.0, 0.05, 0.02]  # away from the box: the hand moves as the cursor did
    np.testing.assert_allclose(hand_target(camera, grabbed, hand, cursor, SCENE, 0.2), hand + [0, 0.05, 0.02])
    drop = BOX.position + [0.01, 0.01, BOX.half_size[2] + DROP_HEIGHT]
    target = hand_target(camera, grabbed, hand, camera + 0.7 * (drop - camera), SCENE, 0.2)  # points at it
    np.testing.assert_allclose(target, drop)
    assert get_task("box").success(target[None], SCENE, False)  # where it drops counts as reaching the box
    low = hand_target(camera, grabbed, hand, grabbed - [0.3, 0.0, 0.5], Scene(), 0.2)
    assert low[2] == pytest.approx(0.2 + TABLE_CLEARANCE)  # never pulled through the table
    assert over_box(camera, grabbed + [0.0, 0.3, 0.0], SCENE) is None


def test_an_object_slides_on_the_table_under_the_cursor() -> None:
    camera = np.array([1.0, -0.5, 0.8])
    grabbed, centre = BOX.position + [0.02, 0.0, 0.015], BOX.position
    moved = slide_on_table(camera, grabbed, centre, grabbed + [0.05, -0.03, 0.0])
    np.testing.assert_allclose(moved, centre + [0.05, -0.03, 0.0])
    far_up = slide_on_table(camera, grabbed, centre, camera + [0.0, 0.0, 1.0])  # the ray misses the table
    np.testing.assert_allclose(far_up, centre)


def test_the_hand_says_why_it_stopped_short() -> None:
    assert why_short(0.005, (), 0.1, 0.28, ()).reason is None
    assert why_short(0.05, ("obstacle",), 0.1, 0.28, ()).reason == "contact"
    assert why_short(0.05, (), 0.4, 0.28, ("r_elbow",)).reason == "reach"
    assert why_short(0.05, (), 0.2, 0.28, ("r_elbow",)) == Follow(0.05, "joint limit", ("r_elbow",))
    world = World("hoap3", "right", Scene())
    world.set_target(world.hand_position() + [0.0, 0.0, 0.5])  # far above the shoulder
    world.step(2.0)
    report = world.follow_report()
    assert report.reason == "reach" and report.gap > FOLLOW_TOLERANCE
    assert "cannot reach" in follow_words(report) and f"{100 * report.gap:.0f} cm" in follow_words(report)
    world.set_target(world.hand_position() - [0.0, 0.0, 0.5])  # down through the table
    world.step(2.0)
    report = world.follow_report()
    assert report.reason == "contact" and "table" in report.detail
    assert "touching the table" in follow_words(report)
    assert follow_words(Follow(0.001, None)) == ""
    assert "right elbow" in follow_words(Follow(0.05, "joint limit", ("r_elbow",)))


def demo(
    path: np.ndarray, rate: float = 100.0, box: np.ndarray | None = None, meta: dict | None = None
) -> Demonstration:
    n = len(path)
    return Demonstration(
        t=np.arange(n) / rate, joint_names=("a", "b", "c", "d"), joint_angles=np.zeros((n, 4)),
        joint_velocities=np.zeros((n, 4)), hand_path=path, gripper=np.zeros(n),
        objects={} if box is None else {"box": np.tile(box, (n, 1))}, robot="hoap3", arm="right",
        meta={"source": "kinesthetic", **(meta or {})},
    )  # fmt: skip


def test_each_demonstration_is_judged_by_the_task() -> None:
    start, goal = np.array([0.25, -0.25, 0.35]), BOX.position + [0.0, 0.0, 0.05]
    s = np.linspace(0.0, 1.0, 200)[:, None]
    smooth = start + (goal - start) * (3 * s**2 - 2 * s**3)  # one bell-shaped speed profile
    verdict = judge(demo(smooth, box=BOX.position), "box", SCENE)
    assert verdict.success is True and verdict.peaks == 1 and verdict.duration == pytest.approx(1.99)
    assert verdict.words == "reached the box · 2.0 s · smooth" and verdict.computed_here
    short = judge(demo(smooth[:120], box=BOX.position), "box", SCENE)
    assert short.success is False and short.words.startswith("missed the box")
    moved = judge(demo(smooth, box=BOX.position + [0.0, 0.15, 0.0]), "box", SCENE)
    assert moved.success is False  # judged against where the box stood when it ended
    jerky = start + (goal - start) * np.repeat(np.linspace(0, 1, 8), 25)[:, None]
    assert speed_peaks(np.arange(200) / 100.0, jerky + 1e-4 * s) > 3
    assert judge(demo(smooth), None, SCENE).success is None
    given = demo(smooth, meta={"verdict": {"success": False}})  # the session's own verdict wins
    assert judge(given, "box", SCENE).success is False and not judge(given, "box", SCENE).computed_here


def test_the_camera_frames_every_point_and_stays_above_the_table() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.1, -0.3, 0.2], [0.3, 0.2, 0.7], size=(40, 3))
    fov, aspect = np.radians(50.0), 1.6
    for direction in VIEWS.values():
        position, look_at = frame_points(points, np.asarray(direction), fov, aspect)
        forward = (look_at - position) / np.linalg.norm(look_at - position)
        right = np.cross(forward, [0, 0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        q = points - position
        depth = q @ forward
        assert np.all(depth > 0)
        x, y = np.abs(q @ right) / depth, np.abs(q @ up) / depth
        assert np.all(y <= np.tan(fov / 2) + 1e-9) and np.all(x <= aspect * np.tan(fov / 2) + 1e-9)
        assert max(y.max() / np.tan(fov / 2), x.max() / (aspect * np.tan(fov / 2))) > 0.8  # not too far
    assert above_table(np.array([0.5, 0.0, 0.1]), 0.2)[2] == pytest.approx(0.25)
    assert above_table(np.array([0.5, 0.0, 0.9]), 0.2) is None


def test_only_the_best_and_the_latest_trials_are_drawn() -> None:
    trials = [(k, -100.0 + (50.0 if k == 3 else 0.0) + 0.01 * k, np.zeros((2, 3))) for k in range(200)]
    shown = shown_trials(trials, None, 5)
    assert [t[0] for t in shown] == [3, 196, 197, 198, 199]
    assert [t[0] for t in shown_trials(trials, 199, 5)] == [195, 196, 197, 198, 199]
    assert len(shown_trials(trials, 3, 1)) == 1 and shown_trials([], None, 5) == []


def test_results_are_numbered_and_contacts_said_plainly() -> None:
    data = {"id": 2, "success": True, "reached_distance": 0.01, "collided_with": ["box"], "H": 1.0}
    words = result_words(data, "hoap3")
    assert words.startswith("Try 3: **It worked.**") and "allowed" in words
    assert "counts as a failure" in touched_words(["obstacle"]) and touched_words([]) == ""
    hit = {**data, "success": False, "reached_distance": 0.008, "collided_with": ["obstacle", "box"]}
    words = result_words(hit, "hoap3")  # there, but through the obstacle: not "missed by 0.8 cm"
    assert words.startswith("Try 3: **It got to the box, but not cleanly.** It bumped into the obstacle")
    missed = result_words({**hit, "reached_distance": 0.146, "collided_with": []}, "hoap3")
    assert missed.startswith("Try 3: **It missed the box by 14.6 cm.**")


def test_the_sessions_own_check_is_shown_with_whether_it_trains() -> None:
    start, goal = np.array([0.25, -0.25, 0.35]), BOX.position + [0.0, 0.0, 0.05]
    path = np.linspace(start, goal, 100)
    check = {"reached": False, "duration": 1.5, "speed_peaks": 1, "smooth": True, "keep": None, "words": ""}
    verdict = judge(demo(path, box=BOX.position), "box", SCENE, check)
    assert not verdict.computed_here and verdict.success is False and verdict.used is False
    assert verdict.words == "missed the box · 1.5 s · smooth · left out of training"
    kept = judge(demo(path, box=BOX.position), "box", SCENE, {**check, "keep": True})
    assert kept.used is True and kept.kept is True and "left out" not in kept.words
