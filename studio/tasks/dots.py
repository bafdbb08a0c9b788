"""The dots task (3.4.1): ipsilateral and contralateral reaching, with and without a target dot.

The thesis stamps a dot on either side of the table; reaching the dot on the arm's side is an ipsilateral
motion, reaching across for the other one contralateral. A scene holds the target dot, "dot" (the other
dot plays no part in the cost, and one name keeps the object frame the same for either arm). Its place on
the thesis's table (:func:`default_scene`) is (:data:`DOT_X`, +-:data:`DOT_Y`), where a HOAP arm cannot
reach across: the robot "is not able to cross the arms sufficiently". The teacher demonstrates on the robot
itself, so its contralateral target lies where the arm still reaches across (:func:`demonstration_scene`:
:data:`CROSSING_MARGIN` inside the crossing limit, which is 4-5 cm past the symmetry axis for HOAP-3 and
about 1 cm for HOAP-2). Reproducing with the dot at the thesis's place sets the situation of fig. 3.8: the
object constraint (alpha_3 = 4/7) calls for the other arm's ipsilateral reach; without the dot
(``dots=False``, no objects at all) only the gesture and the hand path remain and the demonstrating arm's
gesture is the answer (fig. 3.7). alpha = (1/7, 2/7, 4/7) as in the thesis's first experiment.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from studio.arm.posture import goal_posture
from studio.demos.demonstration import Demonstration
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.tasks import scripted
from studio.tasks.base import Task

DOT_SIZE = (0.03, 0.03, 0.006)
"""Full extents of a dot [m] (a disc 3 cm across)."""
DOT_X, DOT_Y = 0.13, 0.10
"""The thesis's table: the dots at (DOT_X, +-DOT_Y) [m]."""
CROSSING_X = 0.12
"""x of the contralateral target of the demonstrations [m], where the HOAP arms reach furthest across."""
CROSSING_MARGIN = 0.01
"""The demonstrations' contralateral target lies this far inside the arm's crossing limit [m] ..."""
JITTER = 0.01
"""... and the dot moves by up to this much between demonstrations, in x and y (uniform) [m]; the
contralateral target moves only back toward the arm's side."""
TOUCH_HEIGHT = 0.05
"""Height of the hand point above the table when the hand touches a dot [m] (the hand is 5 cm thick)."""
LIFT = 0.03
"""The reach rises this much above the straight line at its middle [m]."""
DOT_TOLERANCE = 0.02
"""A reach succeeds when it ends this close to the touch point over a dot [m]."""
REACHES = ("contralateral", "ipsilateral")
STARTS = ("rest", "middle")
"""Where a reach starts: near the arm's rest posture (:func:`studio.tasks.scripted.start_posture`), or with
the hand at the body's middle (:func:`middle_start`), as the thesis's demonstrator reached (3.4.1)."""
MIDDLE_REACH, MIDDLE_INSIDE, MIDDLE_HEIGHT = 0.65, 0.01, 0.06
"""The body's middle: MIDDLE_REACH of the arm's length in front of the shoulder, MIDDLE_INSIDE [m] on the
arm's side of the symmetry axis, MIDDLE_HEIGHT [m] above the table."""
REACH_TIME, HOLD_TIME = 1.6, 0.3
"""Durations [s]: the reach, and holding on the dot."""


def _dot(x: float, y: float) -> Scene:
    return Scene((SceneObject("dot", "dot", [x, y, 0.0], DOT_SIZE),))


def _across(reach: str, arm: str) -> float:
    """+1 when the target lies across the symmetry axis from ``arm`` (y sign relative to the arm's side)."""
    scripted.check_option(reach, "reach", REACHES)
    scripted.side_sign(arm)
    return -1.0 if reach == "contralateral" else 1.0


def default_scene(
    robot: str = "hoap3", arm: str = "right", *, reach: str = "contralateral", dots: bool = True
) -> Scene:
    """The thesis's table: the dot at (DOT_X, +-DOT_Y), across from ``arm`` for ``reach="contralateral"``,
    on its side for "ipsilateral"; with ``dots=False`` an empty table."""
    y = _across(reach, arm) * scripted.side_sign(arm) * DOT_Y
    return place(_dot(DOT_X, y), load_robot(robot)) if dots else Scene()


@functools.cache
def crossing_limit(robot: str, arm: str) -> float:
    """How far across the symmetry axis the arm's hand touches the table at x = :data:`CROSSING_X`: the
    largest reachable |y| [m] on the other side (negative if it does not reach the axis), in 5 mm steps,
    by damped least squares from :func:`studio.tasks.scripted.mean_start`."""
    the_robot = load_robot(robot)
    the_arm = the_robot.arm(arm)
    across = -scripted.side_sign(arm)
    seed = scripted.mean_start(the_arm, robot)
    z = the_robot.table_height + TOUCH_HEIGHT
    reach = -0.1
    for y in np.arange(-0.1, 0.15, 0.005):
        seed, miss = goal_posture(the_arm, np.array([CROSSING_X, across * y, z]), seed)
        if miss > scripted.REACH_TOLERANCE:
            break
        reach = float(y)
    return reach


def middle_start(robot: str, arm: str, jitter: np.ndarray | None = None) -> np.ndarray:
    """A posture (n,) [rad] with the hand at the body's middle (:data:`MIDDLE_REACH` ...), moved by
    ``jitter`` (3,) [m], by damped least squares from :func:`studio.tasks.scripted.mean_start`."""
    the_robot = load_robot(robot)
    the_arm = the_robot.arm(arm)
    length = float(np.linalg.norm(the_arm.hand_position(np.zeros(the_arm.n)) - the_arm.shoulder))
    y = scripted.side_sign(arm) * MIDDLE_INSIDE
    hand = np.array([the_arm.shoulder[0] + MIDDLE_REACH * length, y, the_robot.table_height + MIDDLE_HEIGHT])
    hand = hand if jitter is None else hand + jitter
    return goal_posture(the_arm, hand, scripted.mean_start(the_arm, robot))[0]


def _target(robot: str, arm: str, reach: str) -> tuple[float, float]:
    """Mean (x, y) [m] of the demonstrations' target dot."""
    side = _across(reach, arm) * scripted.side_sign(arm)
    if reach == "ipsilateral":
        return DOT_X, side * DOT_Y
    return CROSSING_X, side * (crossing_limit(robot, arm) - CROSSING_MARGIN)


def demonstration_scene(
    robot: str = "hoap3", arm: str = "right", *, reach: str = "contralateral", dots: bool = True
) -> Scene:
    """The table the teacher demonstrates on: for ``reach="ipsilateral"`` the thesis's; for
    "contralateral" the dot across, :data:`CROSSING_MARGIN` inside the arm's :func:`crossing_limit`."""
    return place(_dot(*_target(robot, arm, reach)), load_robot(robot)) if dots else Scene()


def touch_point(dot: SceneObject) -> np.ndarray:
    """Where the hand point touches ``dot``: :data:`TOUCH_HEIGHT` above the table over its centre, (3,)."""
    table = dot.position[2] - dot.half_size[2]
    return np.array([dot.position[0], dot.position[1], table + TOUCH_HEIGHT])


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """No contact and, when the scene has a dot, the hand ends within :data:`DOT_TOLERANCE` of the touch
    point over it (without a dot the gesture has no target to check)."""
    end = np.asarray(hand_path, float).reshape(-1, 3)[-1]
    dots = [o for o in scene if o.kind == "dot"]
    if collided:
        return False
    return not dots or any(np.linalg.norm(end - touch_point(d)) < DOT_TOLERANCE for d in dots)


def _attempt(world: World, reach: str, dots: bool, origin: str, seed: int, index: int) -> Callable:
    robot, arm = world.robot, world.arm
    x, y = _target(robot.name, arm.side, reach)

    def attempt(rng: np.random.Generator, k: int) -> Demonstration | None:
        dy = rng.uniform(-JITTER, JITTER)
        if reach == "contralateral":
            dy = -abs(dy) * np.sign(y)  # back toward the arm's side, never further across
        dot = np.array([x + rng.uniform(-JITTER, JITTER), y + dy, robot.table_height + DOT_SIZE[2] / 2])
        goal = touch_point(SceneObject("dot", "dot", dot, DOT_SIZE))
        if dots:
            world.set_object_position("dot", dot)
        if origin == "middle":
            q0 = middle_start(robot.name, arm.side, rng.uniform(-JITTER, JITTER, 3))
        else:
            q0 = scripted.start_posture(arm, robot.name, rng)
        start = arm.hand_position(q0)
        via = (start + goal) / 2.0 + np.array([0.0, 0.0, LIFT])
        if start[2] < goal[2] or not scripted.reachable(arm, [via, goal], q0):
            return None
        path = scripted.stroke(start, goal, REACH_TIME, via=via)
        meta = {"task": "dots", "reach": reach, "dots": dots, "start": origin, "seed": seed, "index": index,
                "attempt": k}  # fmt: skip
        demo = scripted.record(
            world, q0, path, REACH_TIME, rng, closed=lambda t: False, hold=HOLD_TIME, meta=meta
        )
        reached = demo is not None and np.linalg.norm(demo.hand_path[-1] - goal) < DOT_TOLERANCE
        return demo if reached else None

    return attempt


def demonstrate(
    robot: str = "hoap3",
    arm: str = "right",
    count: int = 4,
    seed: int = 1,
    *,
    reach: str = "contralateral",
    dots: bool = True,
    start: str = "rest",
) -> list[Demonstration]:
    """``count`` reaches of ``arm`` for the dot of :func:`demonstration_scene` ("contralateral": across;
    "ipsilateral": on the arm's side), recorded as the object "dot" if ``dots`` (without, the same reaches
    and no objects); each from a new start (``start``, one of :data:`STARTS`; the hand's middle moved by up
    to :data:`JITTER` in x, y and z) with the dot moved by up to :data:`JITTER`. Demonstration ``i``
    depends on ``(seed, i)`` only."""
    scripted.check_count(count)
    scripted.check_option(start, "start", STARTS)
    world = World(robot, arm, demonstration_scene(robot, arm, reach=reach, dots=dots))
    return [
        scripted.first_feasible(_attempt(world, reach, dots, start, seed, i), seed, i, "dots")
        for i in range(count)
    ]


DOTS = Task(
    name="dots",
    description=(
        "Reach for a dot on the table with the hand, across the body (contralateral) or on the same side "
        "(ipsilateral), with or without the dot present."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=(1 / 7, 2 / 7, 4 / 7),
    method="gamma-ik",
)
