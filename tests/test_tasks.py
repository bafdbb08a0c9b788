"""The chapter-3 and appendix-A tasks: scenes, scripted teachers and success tests (issue 7)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.session.session import REPRODUCTION_METHODS
from studio.sim.robot import load_robot
from studio.tasks import bucket, chess, dots, stirring, sugar
from studio.tasks.box import BOX
from studio.tasks.lessons import LESSONS, bucket_hand_success

ROBOT = "hoap3"
TASKS = {"chess": chess.CHESS, "sugar": sugar.SUGAR, "stirring": stirring.STIRRING, "dots": dots.DOTS}


def _scene_at_start(demo, scene):
    """``scene`` with every object where the demonstration's recording starts."""
    for name in demo.objects:
        scene = scene.moved(name, demo.objects[name][0])
    return scene


@pytest.fixture(scope="module")
def recorded():
    return {name: task.demonstrate(ROBOT, "right", 3, 1) for name, task in TASKS.items()}


@pytest.fixture(scope="module")
def pairs():
    return bucket.demonstrate_pairs(ROBOT, 2, 1)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_teacher_demonstrations_are_valid_and_succeed(recorded, name) -> None:
    task, arm = TASKS[name], load_robot(ROBOT).arm("right")
    for demo in recorded[name]:
        demo.check_limits(arm.lower, arm.upper, arm.velocity_limit)
        assert demo.arm == "right" and demo.meta["task"] == name
        assert 1.5 <= demo.duration <= 3.5
        assert set(np.unique(demo.gripper)) <= {0.0, 1.0}
        assert task.success(demo.hand_path, _scene_at_start(demo, task.default_scene(ROBOT, "right")), False)
        assert not task.success(
            demo.hand_path, _scene_at_start(demo, task.default_scene(ROBOT, "right")), True
        )


def test_tasks_defaults() -> None:
    for task in (*TASKS.values(), bucket.BUCKET):
        assert task.method in REPRODUCTION_METHODS
        assert sum(task.alphas) == pytest.approx(1.0) and len(task.alphas) == 3
    assert dots.DOTS.alphas == pytest.approx((1 / 7, 2 / 7, 4 / 7))  # 3.4.1, first experiment
    assert stirring.STIRRING.alphas == pytest.approx((1 / 3, 1 / 3, 1 / 3))  # 3.4.3, second experiment


def test_same_seed_same_demonstrations(recorded) -> None:
    again = chess.demonstrate(ROBOT, "right", 2, 1)
    for first, second in zip(recorded["chess"][:2], again, strict=True):
        assert np.array_equal(first.hand_path, second.hand_path)
        assert np.array_equal(first.joint_angles, second.joint_angles)
        assert np.array_equal(first.objects["piece"], second.objects["piece"])
    other = chess.demonstrate(ROBOT, "right", 1, 2)[0]
    assert not np.allclose(other.objects["piece"][0], again[0].objects["piece"][0])


def test_chess_path_never_enters_the_forbidden_volume(recorded) -> None:
    table = load_robot(ROBOT).table_height
    for demo in recorded["chess"]:
        scene = _scene_at_start(demo, chess.default_scene(ROBOT, "right"))
        inside = chess.inside_forbidden(scene)
        assert not inside(demo.hand_path).any()
        grasp = chess.grasp_point(scene)
        assert np.linalg.norm(demo.hand_path[-1] - grasp) < 0.01
        assert demo.gripper[0] == 0.0 and demo.gripper[-1] == 1.0
        # the teacher comes from above: below V's top the hand is over the piece
        low = demo.hand_path[:, 2] < table + chess.V_HEIGHT
        assert low.any() and np.all(np.linalg.norm(demo.hand_path[low, :2] - grasp[:2], axis=1) < 0.01)
    assert not chess.success(recorded["chess"][0].hand_path[:1].repeat(5, axis=0), chess.default_scene())


def test_chess_scene_and_start_line() -> None:
    scene = chess.default_scene(ROBOT, "right")
    assert scene["piece"].position[1] < 0 and {o.kind for o in scene} == {"dot", "forbidden"}
    inside, grasp = chess.inside_forbidden(scene), chess.grasp_point(scene)
    assert inside(grasp + [[0.0, 0.05, -0.03], [0.0, -0.05, -0.03]]).all()  # beside the piece
    assert not inside(grasp + [[0.0, 0.0, 0.0], [-0.05, 0.0, 0.0], [0.0, 0.05, 0.05]]).any()
    assert chess.default_scene(ROBOT, "left")["piece"].position[1] > 0
    starts = chess.start_line(ROBOT, "right", 23)
    hands = np.array([load_robot(ROBOT).arm("right").hand_position(q) for q in starts])
    assert np.allclose(hands[:, [0, 2]], hands[0, [0, 2]], atol=2e-3)  # a horizontal line
    assert np.all(np.diff(hands[:, 1]) < 0) and hands[0, 1] == pytest.approx(0.0, abs=2e-3)
    assert not inside(hands).any()
    # A.2: from the starts in front of the piece the straight approach is allowed, from the others not
    crosses = [inside(h + np.linspace(0, 1, 200)[:, None] * (grasp - h)).any() for h in hands]
    in_front = np.abs(hands[:, 1] - grasp[1]) < chess.SHAFT / 2
    assert in_front.any() and not np.any(np.array(crosses)[in_front])
    assert np.all(np.array(crosses)[np.abs(hands[:, 1] - grasp[1]) > chess.SHAFT])


def test_sugar_teacher_uses_the_hand_on_the_sugars_side() -> None:
    taught = sugar.demonstrate_sides(ROBOT, 2, 3)
    for side, demos in taught.items():
        for demo in demos:
            y = demo.objects["sugar"][0, 1]
            assert demo.arm == side and (y > 0) == (side == "left")
            scene = _scene_at_start(demo, sugar.default_scene(ROBOT, side))
            assert sugar.teacher_arm(scene) == side
            assert sugar.success(demo.hand_path, scene)
            assert np.linalg.norm(demo.hand_path[-1] - sugar.mouth_point(scene)) < sugar.MOUTH_TOLERANCE
            assert demo.gripper[-1] == 1.0 and demo.gripper[0] == 0.0
    with pytest.raises(InvalidInput, match="left hand"):
        sugar.demonstrate(ROBOT, "right", 1, 1, side="left")
    assert sugar.default_scene(ROBOT, "right", side="left")["sugar"].position[1] > 0
    assert sugar.default_scene(ROBOT, "right")["box"].position[1] == 0.0  # on the symmetry axis


def test_stirring_is_cyclic_inside_the_saucepan(recorded) -> None:
    for demo in recorded["stirring"]:
        scene = _scene_at_start(demo, stirring.default_scene(ROBOT, "right"))
        pan = scene["saucepan"]
        footprint = np.all(np.abs(demo.hand_path[:, :2] - pan.position[:2]) <= pan.half_size[:2], axis=1)
        first = int(np.argmax(footprint))
        stir = demo.hand_path[first:]
        assert footprint[first:].all() and np.all(stir[:, 2] > pan.position[2] + pan.half_size[2])
        # from the circle's start the hand goes away and returns near it again, once per turn
        start = demo.hand_path[int(round((stirring.APPROACH_TIME) * 100))]
        distance = np.linalg.norm(demo.hand_path[:, :2] - start[:2], axis=1)
        away = distance > 0.03
        returns = np.count_nonzero(away[:-1] & ~away[1:] & (np.arange(len(away) - 1) > first))
        assert returns >= stirring.TURNS
        assert np.min(distance[-30:]) < 0.01
        assert stirring.turns(stir, pan.position) >= stirring.MIN_TURNS


def test_stirring_locations() -> None:
    centres = {k: stirring.default_scene(ROBOT, "right", location=k)["saucepan"].position for k in "ABCD"}
    assert len({tuple(c) for c in centres.values()}) == 4
    assert all(c[1] < 0 for c in centres.values())
    left = stirring.default_scene(ROBOT, "left", location="B")["saucepan"].position
    assert np.allclose(left, centres["B"] * [1, -1, 1])
    with pytest.raises(InvalidInput, match="location"):
        stirring.default_scene(ROBOT, "right", location="E")


def test_dots_scenes_place_the_dot_where_expected() -> None:
    table = load_robot(ROBOT).table_height
    across = dots.default_scene(ROBOT, "right")["dot"].position  # contralateral: on the left
    assert np.allclose(across[:2], [dots.DOT_X, dots.DOT_Y])
    assert across[2] == pytest.approx(table + dots.DOT_SIZE[2] / 2)
    ipsi = dots.default_scene(ROBOT, "left", reach="ipsilateral")["dot"].position
    assert np.allclose(ipsi[:2], [dots.DOT_X, dots.DOT_Y])
    assert np.allclose(dots.default_scene(ROBOT, "left")["dot"].position[:2], [dots.DOT_X, -dots.DOT_Y])
    assert len(dots.default_scene(ROBOT, "right", dots=False)) == 0
    taught = dots.demonstration_scene(ROBOT, "right")["dot"].position
    limit = dots.crossing_limit(ROBOT, "right")
    assert 0 < taught[1] == pytest.approx(limit - dots.CROSSING_MARGIN)
    assert limit < dots.DOT_Y  # the thesis's dot lies out of reach across
    assert np.allclose(
        dots.demonstration_scene(ROBOT, "right", reach="ipsilateral")["dot"].position, ipsi * [1, -1, 1]
    )


def test_dots_reaches_with_and_without_the_dot(recorded) -> None:
    for demo in recorded["dots"]:
        assert demo.meta["reach"] == "contralateral" and list(demo.objects) == ["dot"]
        assert demo.hand_path[-1, 1] > 0  # across the symmetry axis
        assert demo.objects["dot"][0, 1] <= dots.crossing_limit(ROBOT, "right") - dots.CROSSING_MARGIN + 1e-9
    bare = dots.demonstrate(ROBOT, "right", 1, 1, dots=False)[0]
    assert bare.objects == {} and dots.success(bare.hand_path, dots.default_scene(dots=False))
    assert np.allclose(bare.hand_path, recorded["dots"][0].hand_path, atol=1e-6)
    ipsi = dots.demonstrate(ROBOT, "left", 1, 1, reach="ipsilateral")[0]
    assert ipsi.hand_path[-1, 1] > 0.08
    assert dots.success(
        ipsi.hand_path, _scene_at_start(ipsi, dots.default_scene(ROBOT, "left", reach="ipsilateral"))
    )
    with pytest.raises(InvalidInput, match="reach"):
        dots.demonstrate(ROBOT, "right", 1, 1, reach="both")


def test_bucket_pairs_hold_both_handles(pairs) -> None:
    robot = load_robot(ROBOT)
    for i, pair in enumerate(pairs):
        assert {pair["right"].arm, pair["left"].arm} == {"right", "left"}
        for side, demo in pair.items():
            arm = robot.arm(side)
            demo.check_limits(arm.lower, arm.upper, arm.velocity_limit)
            assert demo.meta["pair"] == i and demo.meta["partner"] != side
            assert demo.gripper[0] == 0.0 and demo.gripper[-1] == 1.0
        assert np.array_equal(pair["right"].objects["bucket"], pair["left"].objects["bucket"])
        moved = pair["right"].objects["bucket"][-1] - pair["right"].objects["bucket"][0]
        assert moved[0] == pytest.approx(-bucket.PULL, abs=1e-3)
        scene = _scene_at_start(pair["right"], bucket.default_scene(ROBOT))
        both = bucket.pair_hand_path(pair)
        assert both.shape[1] == 6 and bucket.success(both, scene)
        one_hand = np.hstack([pair["right"].hand_path, pair["right"].hand_path])
        assert not bucket.success(one_hand, scene)
    with pytest.raises(InvalidInput, match=r"\(T, 6\)"):
        bucket.success(pairs[0]["right"].hand_path, bucket.default_scene(ROBOT))
    halves = bucket.demonstrate(ROBOT, "left", 1, 1)
    assert np.array_equal(halves[0].hand_path, pairs[0]["left"].hand_path)


def test_invalid_arguments_name_the_field() -> None:
    with pytest.raises(InvalidInput, match="count"):
        chess.demonstrate(ROBOT, "right", 0, 1)
    with pytest.raises(InvalidInput, match="arm"):
        stirring.default_scene(ROBOT, "middle")
    with pytest.raises(InvalidInput, match="side"):
        sugar.default_scene(ROBOT, "right", side="up")


ROBOT_TASKS = {
    "hoap2": (BOX, *TASKS.values()),
    "robota2": (BOX, chess.CHESS, sugar.SUGAR, stirring.STIRRING),
}
"""Tasks demonstrated on the other robots: every one on HOAP-2 (the thesis's robot in chapter 3); on Robota
II, which lifts its arm with flexion and abduction (signs opposite to the HOAP's), every one but dots."""


@pytest.mark.parametrize("arm", ["right", "left"])
@pytest.mark.parametrize("robot", sorted(ROBOT_TASKS))
def test_teachers_on_the_other_robots(robot: str, arm: str) -> None:
    """One demonstration of each task, and one of the bucket's pairs, succeeds on each arm."""
    for task in ROBOT_TASKS[robot]:
        demo = task.demonstrate(robot, arm, 1, 5)[0]
        assert demo.robot == robot and demo.arm == arm
        assert task.success(demo.hand_path, _scene_at_start(demo, task.default_scene(robot, arm)))
    pair = bucket.demonstrate_pairs(robot, 1, 5)[0]
    assert bucket.success(
        bucket.pair_hand_path(pair), _scene_at_start(pair[arm], bucket.default_scene(robot))
    )


def test_lessons_name_every_task_and_judge_one_hand(pairs) -> None:
    assert set(LESSONS) == {"box", "chess", "sugar", "bucket", "stirring", "dots"}
    for lesson in LESSONS.values():
        assert lesson.method in REPRODUCTION_METHODS and lesson.title and lesson.teach
        assert lesson.check_variant(None) == (lesson.variants[0] if lesson.variants else None)
    scene = bucket.default_scene(ROBOT, "right")
    for pair in pairs:  # each hand's half of a two-handed demonstration passes the one-hand test
        for arm in bucket.ARMS:
            start = _scene_at_start(pair[arm], scene)
            assert bucket_hand_success(pair[arm].hand_path, start, False, arm)
            assert not bucket_hand_success(pair[arm].hand_path, start, True, arm)
            other = "left" if arm == "right" else "right"
            assert not bucket_hand_success(pair[arm].hand_path, start, False, other)
        unpulled = pair["right"].hand_path[: len(pair["right"].hand_path) // 2]
        assert not bucket_hand_success(unpulled, _scene_at_start(pair["right"], scene), False, "right")
    with pytest.raises(InvalidInput, match="variant.*A"):
        LESSONS["stirring"].check_variant("E")
    with pytest.raises(InvalidInput, match="variant.*no variants"):
        LESSONS["box"].check_variant("A")
    assert LESSONS["dots"].scene(ROBOT, "right", "ipsilateral")["dot"].position[1] < 0
    assert all(o.kind != "obstacle" for o in LESSONS["box"].scene(ROBOT, "right"))
