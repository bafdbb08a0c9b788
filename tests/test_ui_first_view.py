"""The first pose a learner sees: a new session, a robot or arm change and a new table show the teaching
arm at the demonstrations' default start, its hand above the table top where it can be grabbed (Robota
II's ``home`` keyframe has the arms hanging below it)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from studio.session.data import default_start
from studio.session.manager import SessionManager
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.scene import Scene, SceneObject
from studio.sim.world import World
from studio.store.folder import Store
from studio.tasks.teacher import start_offset

CLEAR = 0.05
"""How far above the table top the hand starts at least [m]."""


@pytest.fixture
def manager(tmp_path: Path) -> Iterator[SessionManager]:
    m = SessionManager(Store(tmp_path), recording=False)
    yield m
    m.close()


def mean_start(robot: str, side: str) -> np.ndarray:
    """The scripted teacher's mean start posture (n,) [rad]."""
    arm = load_robot(robot).arm(side)
    return np.clip(arm.rest + start_offset(robot, side), arm.lower, arm.upper)


def hand_height(session) -> float:  # noqa: ANN001
    """Height of the session's hand above its robot's table top [m]."""
    with session.lock:
        hand = session.world().hand_position()
    return float(hand[2] - load_robot(session.robot).table_height)


def test_robota_home_keyframe_hangs_the_hand_below_the_table() -> None:
    """What the fix is for: the world's own reset pose (``home``) puts Robota II's hand under the table."""
    world = World("robota2", "right")
    assert world.hand_position()[2] < load_robot("robota2").table_height


@pytest.mark.parametrize("arm", ["right", "left"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_new_session_shows_the_hand_above_the_table_at_the_default_start(
    manager: SessionManager, robot: str, arm: str
) -> None:
    session = manager.create(robot=robot, arm=arm, task="box")
    assert hand_height(session) > CLEAR
    with session.lock:
        np.testing.assert_allclose(session.world().joint_positions(), mean_start(robot, arm), atol=1e-9)
        assert session.world().arm_contacts() == []


@pytest.mark.parametrize(
    ("robot", "then"), [("hoap3", "robota2"), ("robota2", "hoap2"), ("hoap2", "robota2")]
)
def test_a_robot_or_arm_change_and_a_new_table_keep_the_hand_above_the_table(
    manager: SessionManager, robot: str, then: str
) -> None:
    session = manager.create(robot=robot, task="box")
    session.configure(robot=then)
    assert hand_height(session) > CLEAR
    session.configure(arm="left")
    assert hand_height(session) > CLEAR
    objects = [o.to_dict() for o in session.scene]
    objects[0]["position"][0] += 0.02  # the box moved: the world is reset for the new table
    session.set_scene(objects)
    assert hand_height(session) > CLEAR


def test_a_default_start_that_touches_an_object_gives_way_to_a_clear_one() -> None:
    robot = load_robot("robota2")
    hand = robot.arm("right").hand_position(mean_start("robota2", "right"))
    wall = SceneObject("wall", "obstacle", [*hand[:2], robot.table_height + 0.1], (0.06, 0.06, 0.2))
    world = World("robota2", "right", Scene((wall,)))
    q = default_start(world)
    assert world.arm_contacts() == []
    assert world.hand_position()[2] > robot.table_height + CLEAR
    assert not np.allclose(q, mean_start("robota2", "right"))  # the mean start touched the wall
