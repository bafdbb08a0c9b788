"""The sugar task (3.4.5): take a piece of sugar from a box to the mouth, with the hand on the sugar's side.

An open box (the sugar box) stands centred in front of the robot, on its symmetry axis y = 0; the piece of
sugar (a "dot", visual only) lies in it, left or right of the axis. The teacher grasps the sugar with the
hand on the sugar's side, as in the thesis (the right hand for sugar on the right, y < 0, the left for the
left): over the sugar, down into the box, close the hand, then up to the mouth (:data:`MOUTH`, in front of
the chin, as high as the HOAP arms reach). The sugar stays where it was taken (the recorded object
position is its initial one, the o of y = x - o in (3.29)). Reproduction computes a controller for both
arms and keeps the one of lower cost H (:func:`studio.learn.reproduce.reproduce`); the left/right boundary
of fig. 3.23 lies on the symmetry axis.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.tasks import scripted
from studio.tasks.base import Task

BOX_CENTRE = (0.16, 0.0)
"""Centre of the sugar box on the table, (x, y) [m]: in front of the robot, on its symmetry axis."""
BOX_SIZE = (0.14, 0.26, 0.02)
"""Full extents of the sugar box [m]."""
SUGAR_SIZE = (0.015, 0.015, 0.012)
"""Full extents of the piece of sugar [m]."""
SUGAR_REGION = ((0.15, 0.18), (0.04, 0.09))
"""Where the sugar's centre is drawn, ((xmin, xmax), (|y| min, |y| max)) [m], on the chosen side."""
GRASP_HEIGHT = 0.075
"""Height of the hand point above the table at the grasp [m] (5.5 cm above the rim: the hand is 5 cm
thick, its fingers reach down to the sugar)."""
ABOVE_HEIGHT = 0.11
"""Height above the table of the hand point over the sugar before the descent [m]."""
MOUTH = (0.12, 0.05, 0.13)
"""The mouth point: x [m], |y| [m] on the sugar's side, height above the table [m]."""
GRASP_TOLERANCE = 0.02
"""The hand must pass this close to the grasp point [m] ..."""
MOUTH_TOLERANCE = 0.03
"""... and end this close to the mouth point [m]."""
REACH_TIME, DESCENT_TIME, CLOSE_TIME, BRING_TIME, HOLD_TIME = 1.0, 0.5, 0.2, 1.1, 0.2
"""Durations [s]: over the sugar, down to it, closing the hand, to the mouth, holding there."""
SIDES = ("left", "right")


def _side_of(y: float) -> str:
    return "right" if y < 0 else "left"


def _scene(sugar: np.ndarray) -> Scene:
    x, y = BOX_CENTRE
    return Scene(
        (
            SceneObject("box", "box", [x, y, 0.0], BOX_SIZE),
            SceneObject("sugar", "dot", [sugar[0], sugar[1], 0.0], SUGAR_SIZE),
        )
    )


def default_scene(robot: str = "hoap3", arm: str = "right", *, side: str | None = None) -> Scene:
    """The sugar box with the sugar in the middle of :data:`SUGAR_REGION` on ``side`` (default the arm's)."""
    side = arm if side is None else side
    scripted.check_option(side, "side", SIDES)
    scripted.side_sign(arm)
    (x0, x1), (y0, y1) = SUGAR_REGION
    sugar = np.array([(x0 + x1) / 2, scripted.side_sign(side) * (y0 + y1) / 2])
    return place(_scene(sugar), load_robot(robot))


def _table(scene: Scene) -> float:
    box = scene["box"]
    return float(box.position[2] - box.half_size[2])


def grasp_point(scene: Scene) -> np.ndarray:
    """Where the hand point takes the sugar: over it at :data:`GRASP_HEIGHT` above the table, (3,) [m]."""
    sugar = scene["sugar"].position
    return np.array([sugar[0], sugar[1], _table(scene) + GRASP_HEIGHT])


def mouth_point(scene: Scene) -> np.ndarray:
    """The mouth point (:data:`MOUTH`) on the sugar's side of the axis, (3,) [m]."""
    x, y, height = MOUTH
    return np.array([x, scripted.side_sign(_side_of(scene["sugar"].position[1])) * y, _table(scene) + height])


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """No contact; the hand passed within :data:`GRASP_TOLERANCE` of the grasp point and then ended within
    :data:`MOUTH_TOLERANCE` of the mouth point."""
    path = np.asarray(hand_path, float).reshape(-1, 3)
    distance = np.linalg.norm(path - grasp_point(scene), axis=1)
    if collided or distance.min() >= GRASP_TOLERANCE:
        return False
    return bool(np.linalg.norm(path[-1] - mouth_point(scene)) < MOUTH_TOLERANCE)


def _attempt(world: World, seed: int, index: int) -> Callable:
    robot, arm = world.robot, world.arm
    sign, table = scripted.side_sign(arm.side), robot.table_height

    def attempt(rng: np.random.Generator, k: int) -> Demonstration | None:
        (x0, x1), (y0, y1) = SUGAR_REGION
        world.set_object_position("sugar", [rng.uniform(x0, x1), sign * rng.uniform(y0, y1), 0.0])
        q0 = scripted.start_posture(arm, robot.name, rng)
        grasp, mouth = grasp_point(world.scene), mouth_point(world.scene)
        above = np.array([grasp[0], grasp[1], table + ABOVE_HEIGHT])
        start = arm.hand_position(q0)
        if start[2] < table + ABOVE_HEIGHT or not scripted.reachable(arm, [above, grasp, mouth], q0):
            return None
        taken = REACH_TIME + DESCENT_TIME
        path, duration = scripted.chain(
            [
                (REACH_TIME, scripted.stroke(start, above, REACH_TIME)),
                (DESCENT_TIME, scripted.stroke(above, grasp, DESCENT_TIME)),
                (CLOSE_TIME, scripted.stroke(grasp, grasp, CLOSE_TIME)),
                (BRING_TIME, scripted.stroke(grasp, mouth, BRING_TIME, via=(above + mouth) / 2.0)),
            ]
        )
        meta = {"task": "sugar", "side": arm.side, "seed": seed, "index": index, "attempt": k}
        demo = scripted.record(
            world, q0, path, duration, rng, closed=lambda t: t >= taken, hold=HOLD_TIME, meta=meta
        )
        return demo if demo is not None and success(demo.hand_path, world.scene) else None

    return attempt


def demonstrate(
    robot: str = "hoap3", arm: str = "right", count: int = 6, seed: int = 1, *, side: str | None = None
) -> list[Demonstration]:
    """``count`` demonstrations with the sugar on ``side`` (default the arm's), taken with the hand on that
    side, each with a new sugar position in :data:`SUGAR_REGION` and a new start.

    The teacher grasps with the hand on the sugar's side (3.4.5): a ``side`` other than ``arm`` raises
    :class:`InvalidInput`; use :func:`demonstrate_sides` for both. Demonstration ``i`` depends on
    ``(seed, i)`` only.
    """
    scripted.check_count(count)
    side = arm if side is None else side
    scripted.check_option(side, "side", SIDES)
    if side != arm:
        raise InvalidInput(
            f"arm: {arm!r} for sugar on the {side} side; the teacher grasps with the {side} hand", field="arm"
        )
    world = World(robot, arm, default_scene(robot, arm))
    return [scripted.first_feasible(_attempt(world, seed, i), seed, i, "sugar") for i in range(count)]


def demonstrate_sides(robot: str = "hoap3", count: int = 6, seed: int = 1) -> dict[str, list[Demonstration]]:
    """The two teachings of the thesis: ``count`` demonstrations with the sugar on the left, taken with the
    left hand, and ``count`` on the right with the right hand (the right's seed is ``seed + 1``)."""
    return {side: demonstrate(robot, side, count, seed + (side == "right")) for side in SIDES}


def teacher_arm(scene: Scene) -> str:
    """The arm the teacher takes the sugar of ``scene`` with: the one on its side of the symmetry axis."""
    return _side_of(float(scene["sugar"].position[1]))


SUGAR = Task(
    name="sugar",
    description=(
        "Take the piece of sugar from the box in front of the robot and bring it to the mouth, with the hand "
        "on the sugar's side of the symmetry axis."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=(1 / 3, 1 / 3, 1 / 3),
    method="constraint-ik",
)
