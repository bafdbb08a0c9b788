"""The scripted box-task teacher: reaches the box from above, passes validation, is reproducible."""

from pathlib import Path

import numpy as np
import pytest

from studio.demos.files import load_demonstration
from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.tasks.teacher import BOX_SIZE, demonstrate_box, minimum_jerk_via, teach_box


@pytest.fixture(scope="module")
def demos():
    return demonstrate_box(4, seed=1)


def test_minimum_jerk_via_passes_the_via_point_and_starts_and_ends_at_rest():
    p0, via, goal = np.zeros(3), np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.2, 0.1])
    path = minimum_jerk_via(p0, via, goal, 0.6, 1.0)
    t = np.linspace(0.0, 1.0, 1001)
    x = path(t)
    np.testing.assert_allclose(x[0], p0, atol=1e-12)
    np.testing.assert_allclose(path(np.array([0.6]))[0], via, atol=1e-12)
    np.testing.assert_allclose(x[-1], goal, atol=1e-12)
    velocity = np.gradient(x, t, axis=0)
    assert np.abs(velocity[[0, -1]]).max() < 0.01
    assert np.all(np.isfinite(np.diff(velocity, axis=0)))


def test_demonstrations_end_over_the_box_reached_from_above(demos):
    robot = load_robot("hoap3")
    half = np.asarray(BOX_SIZE) / 2
    rim = robot.table_height + BOX_SIZE[2]
    for demo in demos:
        box = demo.objects["box"][-1]
        end = demo.hand_path[-1]
        assert np.all(np.abs(end[:2] - box[:2]) < half[:2])  # hand xy within the box footprint
        assert end[2] > box[2] - half[2]  # above the box floor
        over = np.all(np.abs(demo.hand_path[:, :2] - box[:2]) < half[:2] + 0.02, axis=1)
        assert np.all(demo.hand_path[over, 2] > rim)  # entered from above: never through a wall
        assert not np.all(np.abs(demo.hand_path[0, :2] - box[:2]) < half[:2])  # it started off the box


def test_demonstrations_pass_validation_with_the_arm_limits(demos):
    arm = load_robot("hoap3").arm("right")
    for index, demo in enumerate(demos):
        demo.check_limits(arm.lower, arm.upper, arm.velocity_limit)
        assert len(demo.t) == 301 and demo.duration == pytest.approx(3.0)  # 3 s at 100 Hz
        assert demo.meta["seed"] == 1 and demo.meta["index"] == index and demo.meta["task"] == "box"
        assert demo.gripper[0] == 1.0 and demo.gripper[-1] == 0.0  # carried, then let go in the box


def test_demonstrations_vary_in_box_position_and_start_posture(demos):
    boxes = np.array([d.objects["box"][0] for d in demos])
    starts = np.array([d.joint_angles[0] for d in demos])
    assert np.min(np.ptp(boxes[:, :2], axis=0)) > 0.01
    assert np.all(np.ptp(starts, axis=0) > 0.05)


def test_same_seed_gives_the_same_files(tmp_path: Path):
    first = teach_box(count=2, seed=7, out=tmp_path / "a")
    second = teach_box(count=2, seed=7, out=tmp_path / "b")
    other = teach_box(count=1, seed=8, out=tmp_path / "c")
    assert [p.name for p in first] == ["box_000.npz", "box_001.npz"]
    for a, b in zip(first, second, strict=True):
        assert a.read_bytes() == b.read_bytes()
        assert a.with_suffix(".json").read_bytes() == b.with_suffix(".json").read_bytes()
    assert other[0].read_bytes() != first[0].read_bytes()
    loaded = load_demonstration(first[1])
    assert loaded.meta["seed"] == 7 and loaded.meta["index"] == 1


def test_demonstration_depends_on_seed_and_index_only():
    alone = demonstrate_box(2, seed=1)[1]
    np.testing.assert_array_equal(alone.hand_path, demonstrate_box(3, seed=1)[1].hand_path)


@pytest.mark.parametrize("count", [0, -1, 2.5, True])
def test_bad_count_rejected(count):
    with pytest.raises(InvalidInput, match="^count:"):
        demonstrate_box(count, seed=1)
