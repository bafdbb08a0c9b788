"""The dots teacher's start option: reaches from the arm's rest side or from the body's middle (3.4.1)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.tasks import dots


@pytest.mark.parametrize("robot", ["hoap2", "hoap3"])
def test_reaches_from_the_middle_start_at_the_bodys_middle(robot: str) -> None:
    middle = load_robot(robot).arm("right").hand_position(dots.middle_start(robot, "right"))
    assert abs(middle[1]) < 0.02  # at the symmetry axis, on the right arm's side
    demos = dots.demonstrate(robot, "right", 3, 2, start="middle")
    rest = dots.demonstrate(robot, "right", 3, 2)
    for d, r in zip(demos, rest, strict=True):
        assert d.meta["start"] == "middle" and r.meta["start"] == "rest"
        assert np.linalg.norm(d.hand_path[0] - middle) < 0.03  # the jitter, 1 cm per axis, plus the settling
        assert d.hand_path[0][1] > r.hand_path[0][1] + 0.05  # the rest start lies well out on the right
        assert d.hand_path[-1][1] > -0.01  # to the axis or across it (HOAP-2 crosses about 1 cm)
    again = dots.demonstrate(robot, "right", 3, 2, start="middle")
    np.testing.assert_array_equal(again[2].joint_angles, demos[2].joint_angles)


def test_an_unknown_start_is_rejected() -> None:
    with pytest.raises(InvalidInput, match="start"):
        dots.demonstrate("hoap3", "right", 1, 1, start="left")
