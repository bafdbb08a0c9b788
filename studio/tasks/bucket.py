"""The bucket task (3.4.5): grasp a bucket by its two handles, one in each hand, and pull it toward the robot.

The bucket is an open box centred in front of the robot; its handles are two posts (kind "dot", visual
only, so the hands close on them) beside its left and right walls. A :class:`studio.sim.world.World` drags one
arm, so the teacher demonstrates each arm in turn on the same plan (bucket position, timing and both start
postures are drawn once per pair): each hand goes over its handle, down onto it, closes, and both pull the
bucket :data:`PULL` toward the robot together (the bucket and its handles move with the hands and are
recorded so; the o of y = x - o (3.29) is then constant while the bucket is held, the thesis's "relative
constraint" from time step 80, fig. 3.14). :func:`demonstrate_pairs` gives the pairs, marked in each
demonstration's meta (``pair``, ``partner``); :func:`demonstrate` one arm's half. The success test takes
both hands' paths side by side, (T, 6): the right hand in columns 0-2, the left in 3-5 (as x_1..x_6 of
fig. 3.14).
"""

from __future__ import annotations

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.tasks import scripted
from studio.tasks.base import Task

BUCKET_SIZE = (0.08, 0.12, 0.05)
"""Full extents of the bucket [m]."""
BUCKET_REGION = ((0.15, 0.17), (-0.01, 0.01))
"""Where the bucket's centre is drawn, ((xmin, xmax), (ymin, ymax)) [m]."""
HANDLE_SIZE = (0.016, 0.016, 0.07)
"""Full extents of a handle post [m]."""
HANDLE_GAP = 0.015
"""Distance from a side wall of the bucket to its handle's axis [m]."""
GRIP_HEIGHT = 0.09
"""Height of the hand point above the table where it holds a handle [m]."""
ABOVE_HEIGHT = 0.12
"""Height above the table of the hand point over the handle before the descent [m]."""
PULL = 0.03
"""How far the hands pull the bucket toward the robot (-x) [m]."""
GRASP_TOLERANCE = 0.02
"""Each hand must pass this close to its handle's grip point and end this close to it pulled [m]."""
REACH_TIME, DESCENT_TIME, CLOSE_TIME, PULL_TIME, HOLD_TIME = 1.0, 0.5, 0.2, 0.7, 0.2
"""Durations [s]: over the handle, down to it, closing the hand, pulling, holding."""
ARMS = ("right", "left")
"""The order of the hands in a pair and in the (T, 6) hand path."""
_HANDLES = {"right": "handle_right", "left": "handle_left"}


def _scene(centre: np.ndarray) -> Scene:
    x, y = centre[:2]
    offset = BUCKET_SIZE[1] / 2.0 + HANDLE_GAP
    return Scene(
        (
            SceneObject("bucket", "box", [x, y, 0.0], BUCKET_SIZE),
            SceneObject("handle_right", "dot", [x, y - offset, 0.0], HANDLE_SIZE),
            SceneObject("handle_left", "dot", [x, y + offset, 0.0], HANDLE_SIZE),
        )
    )


def default_scene(robot: str = "hoap3", arm: str = "right") -> Scene:
    """The bucket in the middle of :data:`BUCKET_REGION` with its two handles (the same for both arms)."""
    scripted.side_sign(arm)
    (x0, x1), (y0, y1) = BUCKET_REGION
    return place(_scene(np.array([(x0 + x1) / 2, (y0 + y1) / 2])), load_robot(robot))


def grip_point(scene: Scene, arm: str) -> np.ndarray:
    """Where ``arm``'s hand point holds its handle: over it at :data:`GRIP_HEIGHT` above the table (3,)."""
    handle = scene[_HANDLES[arm]]
    table = handle.position[2] - handle.half_size[2]
    return np.array([handle.position[0], handle.position[1], table + GRIP_HEIGHT])


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """Both hands at their handles: for the right hand (columns 0-2 of ``hand_path`` (T, 6)) and the left
    (3-5), the hand passes within :data:`GRASP_TOLERANCE` of its grip point (:func:`grip_point`) and ends
    that close to it pulled :data:`PULL` toward the robot; no contact."""
    path = np.asarray(hand_path, float)
    if path.ndim != 2 or path.shape[1] != 6:
        raise InvalidInput(
            f"hand_path: shape {path.shape}, expected (T, 6): right hand then left hand", field="hand_path"
        )
    if collided:
        return False
    for k, arm in enumerate(ARMS):
        hand, grip = path[:, 3 * k : 3 * k + 3], grip_point(scene, arm)
        pulled = grip - np.array([PULL, 0.0, 0.0])
        if np.linalg.norm(hand - grip, axis=1).min() >= GRASP_TOLERANCE:
            return False
        if np.linalg.norm(hand[-1] - pulled) >= GRASP_TOLERANCE:
            return False
    return True


def pair_hand_path(pair: dict[str, Demonstration]) -> np.ndarray:
    """Both hands' paths of a pair side by side, (T, 6): right then left (the input of :func:`success`)."""
    count = min(len(pair[a].t) for a in ARMS)
    return np.hstack([pair[a].hand_path[:count] for a in ARMS])


def _record_arm(
    world: World, q0: np.ndarray, centre: np.ndarray, rng: np.random.Generator, meta: dict
) -> Demonstration | None:
    """One arm's half of a pair, the bucket starting at ``centre``."""
    table = world.robot.table_height
    start_scene = _scene(centre)
    for o in start_scene:
        world.set_object_position(o.name, o.position)
    grip = grip_point(world.scene, world.arm.side)
    above = np.array([grip[0], grip[1], table + ABOVE_HEIGHT])
    pulled = grip - np.array([PULL, 0.0, 0.0])
    start = world.arm.hand_position(q0)
    if start[2] < above[2] or not scripted.reachable(world.arm, [above, grip, pulled], q0):
        return None
    path, duration = scripted.chain(
        [
            (REACH_TIME, scripted.stroke(start, above, REACH_TIME)),
            (DESCENT_TIME, scripted.stroke(above, grip, DESCENT_TIME)),
            (CLOSE_TIME, scripted.stroke(grip, grip, CLOSE_TIME)),
            (PULL_TIME, scripted.stroke(grip, pulled, PULL_TIME)),
        ]
    )
    taken = REACH_TIME + DESCENT_TIME

    def carry(w: World, t: float) -> None:
        if t > taken + CLOSE_TIME:
            shift = path(np.array([t]))[0] - grip
            for o in start_scene:
                w.set_object_position(o.name, o.position + [shift[0], shift[1], 0.0])

    demo = scripted.record(
        world, q0, path, duration, rng, closed=lambda t: t >= taken, hold=HOLD_TIME, meta=meta, move=carry
    )
    for o in start_scene:  # the scene the success test sees: the bucket where it started
        world.set_object_position(o.name, o.position)
    return demo


def _pair(worlds: dict[str, World], seed: int, index: int) -> dict[str, Demonstration]:
    def attempt(rng: np.random.Generator, k: int) -> dict[str, Demonstration] | None:
        (x0, x1), (y0, y1) = BUCKET_REGION
        centre = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), 0.0])
        starts = {a: scripted.start_posture(worlds[a].arm, worlds[a].robot.name, rng) for a in ARMS}
        noise = {a: np.random.default_rng(rng.integers(2**32)) for a in ARMS}
        pair = {}
        for a in ARMS:
            meta = {
                "task": "bucket",
                "seed": seed,
                "index": index,
                "attempt": k,
                "pair": index,
                "partner": ARMS[1 - ARMS.index(a)],
            }
            pair[a] = _record_arm(worlds[a], starts[a], centre, noise[a], meta)
            if pair[a] is None:
                return None
        return pair if success(pair_hand_path(pair), worlds["right"].scene) else None

    return scripted.first_feasible(attempt, seed, index, "bucket")


def demonstrate_pairs(robot: str = "hoap3", count: int = 6, seed: int = 1) -> list[dict[str, Demonstration]]:
    """``count`` two-handed demonstrations, each ``{"right": Demonstration, "left": Demonstration}``
    recorded one arm after the other on one plan (new bucket position in :data:`BUCKET_REGION`, new
    starts); pair ``i`` depends on ``(seed, i)`` only."""
    scripted.check_count(count)
    worlds = {a: World(robot, a, default_scene(robot, a)) for a in ARMS}
    return [_pair(worlds, seed, i) for i in range(count)]


def demonstrate(
    robot: str = "hoap3", arm: str = "right", count: int = 6, seed: int = 1
) -> list[Demonstration]:
    """``arm``'s halves of :func:`demonstrate_pairs` (the other arm's halves come from the same call with
    the other arm: the pairs depend on ``(seed, i)`` only)."""
    scripted.side_sign(arm)
    return [pair[arm] for pair in demonstrate_pairs(robot, count, seed)]


BUCKET = Task(
    name="bucket",
    description=(
        "Take the bucket by its two handles, one in each hand, and pull it toward the robot; both arms are "
        "demonstrated, one after the other."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=(1 / 3, 1 / 3, 1 / 3),
    method="constraint-ik",
)
