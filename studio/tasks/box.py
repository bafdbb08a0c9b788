"""The box task (thesis 4.6, 4.8, 5.3): put an object into a box by reaching it from above, with an obstacle.

The right hand starts lifted to the side (the teacher's start posture,
:data:`studio.tasks.teacher.START_OFFSETS`)
and must end over the box's opening, reached from above ("by looming over the box"); an obstacle stands
between the start and the box, where it blocks the DS modulated by the demonstrations from the default start.
The thesis's experiment moves the start along a vertical line (:func:`start_line`), box and obstacle fixed.
"""

from __future__ import annotations

import numpy as np

from studio.arm.posture import goal_posture
from studio.arm.rollout import ALPHAS
from studio.arm.setup import reached
from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.tasks.base import Task
from studio.tasks.teacher import BOX_SIZE, demonstrate_box, start_offset

BOX_POSITION = (0.18, -0.10)
"""Centre of the box on the table for the right arm, (x, y) [m]; mirrored in y for the left."""
OBSTACLE_POSITION = (0.18, -0.20)
"""Centre of the obstacle, (x, y) [m]: between the start's hand (y about -0.25) and the box's near wall."""
OBSTACLE_SIZE = (0.10, 0.03, 0.10)
"""Full extents of the obstacle [m]: a wall 10 cm high, its top 4 cm above the box's goal point."""
START_LINE = ((0.155, -0.26), (0.40, 0.52))
"""The thesis's vertical line of hand starts: (x, y) and the z range [m] (4.6.1)."""


def _sign(arm: str) -> float:
    if arm not in ("left", "right"):
        raise InvalidInput(f"arm: {arm!r}, expected 'left' or 'right'", field="arm")
    return 1.0 if arm == "right" else -1.0


def default_scene(robot: str = "hoap3", arm: str = "right", *, obstacle: bool = True) -> Scene:
    """The box in front of the hand and, with ``obstacle``, the wall between the start and the box."""
    sign = _sign(arm)
    x, y = BOX_POSITION
    objects = [SceneObject("box", "box", [x, sign * y, 0.0], BOX_SIZE)]
    if obstacle:
        ox, oy = OBSTACLE_POSITION
        objects.append(SceneObject("obstacle", "obstacle", [ox, sign * oy, 0.0], OBSTACLE_SIZE))
    return place(Scene(tuple(objects)), load_robot(robot))


def demonstrate(
    robot: str = "hoap3", arm: str = "right", count: int = 6, seed: int = 1
) -> list[Demonstration]:
    """``count`` demonstrations by the scripted teacher (:func:`studio.tasks.teacher.demonstrate_box`), each
    with a
    new box position and start, without the obstacle (as in the thesis)."""
    return demonstrate_box(count, seed, robot=robot, arm=arm)


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """The box was reached from above: no contact, and the hand ends over the opening, inside the footprint
    and less than 8 cm above the rim (:func:`studio.arm.rollout.reached`)."""
    hand = np.asarray(hand_path, float).reshape(-1, 3)[-1]
    return not collided and reached(hand, hand, scene["box"])


def start_line(robot: str = "hoap3", arm: str = "right", count: int = 23) -> list[np.ndarray]:
    """``count`` start postures (n,) whose hands lie evenly on the vertical line :data:`START_LINE`, lowest
    first (the thesis's 23 starting positions), by damped least squares from the teacher's start posture."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidInput(f"count: {count!r}, expected an integer >= 1", field="count")
    the_arm = load_robot(robot).arm(arm)
    sign = _sign(arm)
    seed = np.clip(the_arm.rest + start_offset(robot, arm), the_arm.lower, the_arm.upper)
    (x, y), (z0, z1) = START_LINE
    return [goal_posture(the_arm, np.array([x, sign * y, z]), seed)[0] for z in np.linspace(z0, z1, count)]


BOX = Task(
    name="box",
    description=(
        "Put an object into a box: reach the box from above and end over its opening, going around the "
        "obstacle that stands between the hand and the box."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=ALPHAS,
    method="potential-field",
)
