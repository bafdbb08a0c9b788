"""The chess task (appendix A.1; 3.4.5): grasp a chess piece from the required direction, never from a side.

The piece (a small "dot" standing on the table, visual only so the hand can close on it) has the forbidden
volume V on both its sides: two slabs of kind "forbidden" beside it, from the table up to :data:`V_HEIGHT`,
leaving a corridor :data:`SHAFT` wide along x through the piece. A hand that comes from a side passes
through V; one that comes from above, or straight from in front of the piece, reaches the grasp point
(:data:`GRASP_LIFT` above the piece's top) without entering it. The reward (A.1)-(A.2) penalises each step
of the hand inside V (:func:`inside_forbidden` gives its membership test). The teacher grasps from above,
the solution the thesis's robot preferred when it did not start in front of the piece: the hand moves level
above V over the piece, comes down onto it and closes. The starts of the relearning experiment (A.2) lie on
a horizontal line below V's top, from in front of the robot to its right (:func:`start_line`): from the
starts in front of the piece the straight approach is allowed, from the others it crosses V.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from studio.arm.posture import goal_posture
from studio.arm.setup import GOAL_TOLERANCE
from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.tasks import scripted
from studio.tasks.base import Task

PIECE_SIZE = (0.02, 0.02, 0.03)
"""Full extents of the piece [m] (a cylinder 2 cm across, 3 cm high)."""
PIECE_REGION = ((0.155, 0.18), (0.08, 0.14))
"""Where the piece's centre is drawn, ((xmin, xmax), (|y| min, |y| max)) [m], on the arm's side."""
GRASP_LIFT = 0.03
"""Height of the hand point above the piece's top at the grasp [m] (the fingers reach down to it)."""
SHAFT = 0.05
"""Width of the corridor between the two slabs of V, centred on the piece [m]."""
V_LENGTH, V_DEPTH = 0.06, 0.045
"""Extent of each slab along x (centred on the piece) and across, in y [m]."""
V_HEIGHT = 0.09
"""Height of V above the table [m]: 3 cm above the grasp point."""
ABOVE_HEIGHT = 0.13
"""Height above the table of the hand point at the top of the shaft, where the descent begins [m]."""
TRAVEL_TIME, DESCENT_TIME, HOLD_TIME = 1.3, 0.9, 0.3
"""Durations [s]: to the top of the shaft, down onto the piece, holding the piece (hand closed)."""
START_LINE = ((0.12, (0.0, 0.2)), 0.06)
"""The A.2 line of starts: x [m], the |y| range from in front of the robot to its side [m], and the
height above the table [m]."""


def _scene(piece: np.ndarray) -> Scene:
    """The piece at ``piece`` (3,) [m, z = table top] and the two slabs of V beside it."""
    x, y, table = piece
    offset, size = (SHAFT + V_DEPTH) / 2.0, (V_LENGTH, V_DEPTH, V_HEIGHT)
    slabs = {"V_left": y + offset, "V_right": y - offset}
    objects = [SceneObject("piece", "dot", [x, y, table], PIECE_SIZE)]
    objects += [
        SceneObject(n, "forbidden", [x, side, table + V_HEIGHT / 2.0], size) for n, side in slabs.items()
    ]
    return Scene(tuple(objects))


def default_scene(robot: str = "hoap3", arm: str = "right") -> Scene:
    """The piece in the middle of :data:`PIECE_REGION` on the arm's side, with V around it."""
    (x0, x1), (y0, y1) = PIECE_REGION
    the_robot = load_robot(robot)
    piece = np.array([(x0 + x1) / 2, scripted.side_sign(arm) * (y0 + y1) / 2, the_robot.table_height])
    return place(_scene(piece), the_robot)


def grasp_point(scene: Scene) -> np.ndarray:
    """Where the hand point grasps the piece: :data:`GRASP_LIFT` above its top, (3,) [m]."""
    piece = scene["piece"]
    return piece.position + np.array([0.0, 0.0, piece.half_size[2] + GRASP_LIFT])


def inside_forbidden(scene: Scene) -> Callable[[np.ndarray], np.ndarray]:
    """Membership test of V for (A.2): ``inside(position (N, 3)) -> bool (N,)``, any forbidden object."""
    volumes = [(o.position, o.half_size) for o in scene if o.kind == "forbidden"]

    def inside(position: np.ndarray) -> np.ndarray:
        p = np.asarray(position, float).reshape(-1, 3)
        hit = np.zeros(len(p), bool)
        for centre, half in volumes:
            hit |= np.all(np.abs(p - centre) <= half, axis=1)
        return hit

    return inside


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """No contact, the hand never entered V, and it ends within :data:`studio.arm.setup.GOAL_TOLERANCE` of
    the grasp point (:func:`grasp_point`): the piece was not reached from a side."""
    path = np.asarray(hand_path, float).reshape(-1, 3)
    if collided or np.any(inside_forbidden(scene)(path)):
        return False
    return bool(np.linalg.norm(path[-1] - grasp_point(scene)) < GOAL_TOLERANCE)


def _attempt(world: World, seed: int, index: int) -> Callable:
    robot, arm = world.robot, world.arm
    table = robot.table_height

    def attempt(rng: np.random.Generator, k: int) -> Demonstration | None:
        (x0, x1), (y0, y1) = PIECE_REGION
        piece = np.array([rng.uniform(x0, x1), scripted.side_sign(arm.side) * rng.uniform(y0, y1), table])
        scene = _scene(piece)
        for o in scene:
            world.set_object_position(o.name, o.position)
        q0 = scripted.start_posture(arm, robot.name, rng)
        grasp = grasp_point(world.scene)
        above = np.array([grasp[0], grasp[1], table + ABOVE_HEIGHT])
        start = arm.hand_position(q0)
        if not scripted.reachable(arm, [above, grasp], q0):
            return None
        path, duration = scripted.chain(
            [
                (TRAVEL_TIME, scripted.stroke(start, above, TRAVEL_TIME)),
                (DESCENT_TIME, scripted.stroke(above, grasp, DESCENT_TIME)),
            ]
        )
        inside = inside_forbidden(world.scene)
        if np.any(inside(path(np.linspace(0.0, duration, 300)))):
            return None
        meta = {"task": "chess", "seed": seed, "index": index, "attempt": k, "grasp_point": grasp.tolist()}
        demo = scripted.record(
            world, q0, path, duration, rng, closed=lambda t: t >= duration, hold=HOLD_TIME, meta=meta
        )
        return demo if demo is not None and success(demo.hand_path, world.scene) else None

    return attempt


def demonstrate(
    robot: str = "hoap3", arm: str = "right", count: int = 6, seed: int = 1
) -> list[Demonstration]:
    """``count`` demonstrations, each with a new piece position in :data:`PIECE_REGION` and a new start;
    demonstration ``i`` depends on ``(seed, i)`` only."""
    scripted.check_count(count)
    world = World(robot, arm, default_scene(robot, arm))
    return [scripted.first_feasible(_attempt(world, seed, i), seed, i, "chess") for i in range(count)]


def start_line(robot: str = "hoap3", arm: str = "right", count: int = 23) -> list[np.ndarray]:
    """``count`` start postures (n,) whose hands lie evenly on the horizontal line :data:`START_LINE`, from
    in front of the robot to the arm's side (the 23 starts of A.2), by damped least squares, each posture
    from the previous one."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidInput(f"count: {count!r}, expected an integer >= 1", field="count")
    the_robot = load_robot(robot)
    the_arm = the_robot.arm(arm)
    (x, (y0, y1)), height = START_LINE
    seed = scripted.mean_start(the_arm, robot)
    z = the_robot.table_height + height
    starts = []
    for y in np.linspace(y0, y1, count):  # each from the previous one, so the postures vary smoothly
        seed = goal_posture(the_arm, np.array([x, scripted.side_sign(arm) * y, z]), seed)[0]
        starts.append(seed)
    return starts


CHESS = Task(
    name="chess",
    description=(
        "Grasp a chess piece from above or from in front, never from a side: reach the piece without "
        "entering the forbidden volume beside it and close the hand."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=(1 / 3, 1 / 3, 1 / 3),
    method="ds",
)
