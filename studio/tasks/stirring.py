"""The stirring task (3.4.3, "stirring the fondue"): cyclic motions of the hand inside a saucepan.

The saucepan is an open box ("box" kind) at one of four locations (:data:`LOCATIONS`, fig. 3.12): A is
where it stood during the demonstrations, in front of the arm; B lies toward the middle, D further forward
and outward, and C in front of the robot, forward and near the axis, where the arm reaches the pan only
stretched (the thesis's C is "higher up in front of the robot"; our pan rests on the table). The
directions are those of :mod:`studio.lab.ch3_demos`. The teacher demonstrates wherever the arm reaches the
whole circle: at A-D on HOAP-3, at A and B on HOAP-2, whose shorter arm reaches C and D only in part (a
reproduction there is the test of fig. 3.9). The hand,
closed on the stick, comes over the pan and circles :data:`TURNS` times around its centre at
:data:`CIRCLE_RADIUS`, :data:`STIR_HEIGHT` above the rim, starting and ending at rest (a minimum-jerk phase).
The thesis weights gesture and hand location equally, alpha = 1/3 each, and expects gamma* near 0 at A
(fig. 3.9).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.tasks import scripted
from studio.tasks.base import Task

PAN_SIZE = (0.12, 0.12, 0.03)
"""Full extents of the saucepan [m]."""
LOCATIONS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"A": (0.17, 0.13), "B": (0.17, 0.07), "C": (0.20, 0.04), "D": (0.20, 0.16)}
)
"""Centre of the saucepan for the right arm, (x, |y|) [m] on the arm's side; mirrored for the left."""
SPREAD = 0.01
"""Half range of the pan's position across demonstrations, in x and y [m] (uniform)."""
CIRCLE_RADIUS = 0.025
"""Radius of the stirring circle around the pan's centre [m]."""
STIR_HEIGHT = 0.055
"""Height of the hand point above the rim while stirring [m] (the stick reaches into the pan)."""
TURNS = 2
"""Turns of the stirring circle per demonstration."""
PHASE_SPREAD = 0.2
"""Standard deviation of the starting angle on the circle [rad]."""
MIN_TURNS = 1.5
"""The success test asks this many turns around the pan's centre [turns]."""
INSIDE_MARGIN = 0.01
"""While stirring the hand stays this far inside the pan's footprint [m]."""
APPROACH_TIME, STIR_TIME, HOLD_TIME = 0.8, 1.8, 0.2
"""Durations [s]: to the circle's start, the turns, holding at the end."""


def _centre(location: str, arm: str) -> np.ndarray:
    scripted.check_option(location, "location", tuple(LOCATIONS))
    x, y = LOCATIONS[location]
    return np.array([x, scripted.side_sign(arm) * y, 0.0])


def default_scene(robot: str = "hoap3", arm: str = "right", *, location: str = "A") -> Scene:
    """The saucepan at ``location`` ("A" .. "D", :data:`LOCATIONS`) on the arm's side."""
    return place(
        Scene((SceneObject("saucepan", "box", _centre(location, arm), PAN_SIZE),)), load_robot(robot)
    )


def _circle(centre: np.ndarray, height: float, rng: np.random.Generator) -> tuple[Callable, np.ndarray]:
    """The stirring path (t in [0, STIR_TIME]) and its start point: counter-clockwise seen from above, from
    the pan's near side (toward the robot) spread by :data:`PHASE_SPREAD`, so that the time-indexed
    demonstrations stay in phase."""
    phase0 = np.pi + rng.normal(0.0, PHASE_SPREAD)

    def path(t: np.ndarray) -> np.ndarray:
        s = np.clip(np.asarray(t, float) / STIR_TIME, 0.0, 1.0)
        phase = phase0 + 2 * np.pi * TURNS * (10 * s**3 - 15 * s**4 + 6 * s**5)
        ring = CIRCLE_RADIUS * np.stack([np.cos(phase), np.sin(phase), np.zeros_like(phase)], axis=1)
        return centre + np.array([0.0, 0.0, height]) + ring

    return path, path(np.zeros(1))[0]


def turns(hand_path: np.ndarray, centre: np.ndarray) -> float:
    """Signed turns of the hand around ``centre`` in the table plane (unwrapped angle / 2 pi)."""
    d = np.asarray(hand_path, float)[:, :2] - np.asarray(centre, float)[:2]
    angle = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return float((angle[-1] - angle[0]) / (2 * np.pi))


def _inside(hand_path: np.ndarray, pan: SceneObject) -> np.ndarray:
    rim = pan.position[2] + pan.half_size[2]
    flat = np.all(np.abs(hand_path[:, :2] - pan.position[:2]) <= pan.half_size[:2] - INSIDE_MARGIN, axis=1)
    return flat & (hand_path[:, 2] > rim)


def success(hand_path: np.ndarray, scene: Scene, collided: bool = False) -> bool:
    """No contact; from when the hand first comes over the saucepan (:data:`INSIDE_MARGIN` inside its
    footprint, above the rim) it stays there to the end and turns :data:`MIN_TURNS` times around the
    pan's centre."""
    path = np.asarray(hand_path, float).reshape(-1, 3)
    pan = scene["saucepan"]
    inside = _inside(path, pan)
    if collided or not np.any(inside):
        return False
    first = int(np.argmax(inside))
    return bool(np.all(inside[first:]) and abs(turns(path[first:], pan.position)) >= MIN_TURNS)


def _attempt(world: World, location: str, seed: int, index: int) -> Callable:
    robot, arm = world.robot, world.arm

    def attempt(rng: np.random.Generator, k: int) -> Demonstration | None:
        centre = _centre(location, arm.side) + np.append(rng.uniform(-SPREAD, SPREAD, 2), 0.0)
        world.set_object_position("saucepan", centre)
        pan = world.scene["saucepan"]
        circle, entry = _circle(pan.position, pan.half_size[2] + STIR_HEIGHT, rng)
        q0 = scripted.start_posture(arm, robot.name, rng)
        start = arm.hand_position(q0)
        ring = circle(np.linspace(0.0, STIR_TIME, 12))
        if start[2] < entry[2] or not scripted.reachable(arm, [entry, *ring], q0):
            return None
        path, duration = scripted.chain(
            [(APPROACH_TIME, scripted.stroke(start, entry, APPROACH_TIME)), (STIR_TIME, circle)]
        )
        meta = {
            "task": "stirring",
            "location": location,
            "seed": seed,
            "index": index,
            "attempt": k,
            "turns": TURNS,
        }
        demo = scripted.record(
            world, q0, path, duration, rng, closed=lambda t: True, hold=HOLD_TIME, meta=meta
        )
        return demo if demo is not None and success(demo.hand_path, world.scene) else None

    return attempt


def demonstrate(
    robot: str = "hoap3", arm: str = "right", count: int = 4, seed: int = 1, *, location: str = "A"
) -> list[Demonstration]:
    """``count`` stirring demonstrations with the saucepan at ``location`` (default "A", where the thesis
    demonstrated), spread by :data:`SPREAD`, each from a new start and starting angle;
    demonstration ``i`` depends on ``(seed, i)`` only."""
    scripted.check_count(count)
    world = World(robot, arm, default_scene(robot, arm, location=location))
    return [
        scripted.first_feasible(_attempt(world, location, seed, i), seed, i, "stirring") for i in range(count)
    ]


STIRRING = Task(
    name="stirring",
    description=(
        "Stir the fondue: bring the hand over the saucepan and turn it in circles inside the pan's rim; "
        "the pan can be moved to locations A-D."
    ),
    default_scene=default_scene,
    demonstrate=demonstrate,
    success=success,
    alphas=(1 / 3, 1 / 3, 1 / 3),
    method="gamma-ik",
)
