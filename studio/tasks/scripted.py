"""What the scripted teachers of the chapter-3 tasks share: a start, a planned hand path, its recording.

Each teacher plans a hand path as minimum-jerk strokes (:func:`studio.tasks.teacher.minimum_jerk_via`) joined
at
rest, and :func:`record` drags the simulated arm along it at :data:`studio.tasks.teacher.DRAG_RATE` with a few
millimetres of smooth tremor, opening and closing the hand on a schedule, as a person's hand would (4.6).
Demonstration ``i`` of seed ``s`` draws from ``SeedSequence(s, spawn_key=(i,))`` (:func:`demonstration_rng`),
so it depends on ``(s, i)`` only. The tasks' geometry is set for the HOAP arms (HOAP-3 and HOAP-2): the
objects' (x, y) are in metres, their heights above the robot's table. Robota II's arm, about as long, does
every task but dots, where its forearm meets its chest on the contralateral reach.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import DemonstrationError, InvalidInput
from studio.sim.robot import Arm
from studio.sim.world import World
from studio.tasks.teacher import (
    DRAG_RATE,
    MAX_ATTEMPTS,
    SETTLE_TIME,
    START_SPREAD,
    minimum_jerk_via,
    smooth_noise,
    start_offset,
)

Path = Callable[[np.ndarray], np.ndarray]
"""``path(t (T,)) -> (T, 3)`` hand target [m] at times t [s]."""
Drawn = TypeVar("Drawn")
REACH_TOLERANCE = 0.003
"""A point is reachable when damped least squares brings the model's hand this close to it [m]."""


def side_sign(arm: str) -> float:
    """-1 for the right arm (its side of the table is y < 0), +1 for the left; InvalidInput otherwise."""
    if arm not in ("left", "right"):
        raise InvalidInput(f"arm: {arm!r}, expected 'left' or 'right'", field="arm")
    return -1.0 if arm == "right" else 1.0


def check_count(count: int) -> None:
    """InvalidInput unless ``count`` is an integer in [1, 1000]."""
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 1000:
        raise InvalidInput(f"count: {count!r}, expected an integer in [1, 1000]", field="count")


def check_option(value: str, name: str, options: Sequence[str]) -> None:
    """InvalidInput naming ``name`` unless ``value`` is one of ``options``."""
    if value not in options:
        raise InvalidInput(f"{name}: {value!r}, expected one of {list(options)}", field=name)


def demonstration_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of demonstration ``index`` of ``seed`` (independent of the other demonstrations)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def mean_start(arm: Arm, robot: str) -> np.ndarray:
    """The box teacher's mean start: the arm lifted to the side (:data:`studio.tasks.teacher.START_OFFSETS`,
    mirrored for the left arm), within the joint limits (n,) [rad]."""
    return np.clip(arm.rest + start_offset(robot, arm.side), arm.lower, arm.upper)


def start_posture(arm: Arm, robot: str, rng: np.random.Generator) -> np.ndarray:
    """:func:`mean_start` spread by :data:`studio.tasks.teacher.START_SPREAD` [rad], within the joint
    limits."""
    noise = rng.normal(0.0, START_SPREAD, size=len(arm.rest))
    return np.clip(mean_start(arm, robot) + noise, arm.lower, arm.upper)


def reachable(arm: Arm, points: Sequence[np.ndarray], q0: np.ndarray, iterations: int = 100) -> bool:
    """Whether damped least squares from ``q0`` puts the model's hand within :data:`REACH_TOLERANCE` of
    each of ``points`` (each (3,) [m]), within the joint limits."""
    for point in points:
        q = np.asarray(q0, float).copy()
        for _ in range(iterations):
            x, J = arm.forward(q)
            step = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), point - x)
            q = np.clip(q + step, arm.lower, arm.upper)
        if np.linalg.norm(arm.hand_position(q) - point) > REACH_TOLERANCE:
            return False
    return True


def stroke(p0: np.ndarray, goal: np.ndarray, duration: float, via: np.ndarray | None = None) -> Path:
    """A minimum-jerk stroke from rest at ``p0`` to rest at ``goal`` in ``duration`` [s], through ``via``
    at 60 % of the time if given (Flash & Hogan 1985)."""
    p0, goal = np.asarray(p0, float), np.asarray(goal, float)
    middle = (p0 + goal) / 2.0 if via is None else np.asarray(via, float)
    t_via = duration * (0.5 if via is None else 0.6)
    return minimum_jerk_via(p0, middle, goal, t_via, duration)


def chain(pieces: Sequence[tuple[float, Path]]) -> tuple[Path, float]:
    """Concatenate ``(duration, path)`` pieces, each timed from its own start; return the path and its
    total duration [s]. Each piece should start where the previous one ends."""
    starts = np.concatenate([[0.0], np.cumsum([d for d, _ in pieces])])

    def path(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(pieces) - 1)
        out = np.empty((len(t), 3))
        for k, (_, piece) in enumerate(pieces):
            mask = index == k
            if np.any(mask):
                out[mask] = piece(t[mask] - starts[k])
        return out

    return path, float(starts[-1])


def record(
    world: World,
    q0: np.ndarray,
    path: Path,
    duration: float,
    rng: np.random.Generator,
    *,
    closed: Callable[[float], bool],
    hold: float,
    meta: dict,
    move: Callable[[World, float], None] | None = None,
) -> Demonstration | None:
    """Drag ``world``'s arm from ``q0`` along ``path`` for ``duration`` [s] and record it.

    The hand command follows ``closed(t)`` (h = 1 while True); after the path the hand holds still for
    ``hold`` [s]; ``move(world, t)``, if given, moves the objects before each drag tick (an object the hand
    carries). The world is reset first; its objects start where ``world.scene`` has them. Returns None when
    the arm touches an object or the table at the start or at a drag tick, or the recording leaves the
    arm's joint or speed limits (the teacher then draws again).
    """
    world.reset()
    world.set_joint_positions(q0)
    if world.arm_contacts():
        return None
    world.set_gripper(closed(0.0))
    world.step(SETTLE_TIME)
    ticks = np.arange(1, round(duration * DRAG_RATE) + 1) / DRAG_RATE
    targets = path(ticks) + smooth_noise(rng, ticks, duration)
    world.start_recording()
    for tick, target in zip(ticks, targets, strict=True):
        if move is not None:
            move(world, float(tick))
        world.set_gripper(closed(float(tick)))
        world.set_target(target)
        world.step(1.0 / DRAG_RATE)
        if world.arm_contacts():
            world.stop_recording()
            return None
    world.step(hold)
    demo = world.stop_recording(meta={"source": "teacher", **meta})
    try:
        demo.check_limits(world.arm.lower, world.arm.upper, world.arm.velocity_limit)
    except DemonstrationError:
        return None
    return demo


def first_feasible(
    attempt: Callable[[np.random.Generator, int], Drawn | None],
    seed: int,
    index: int,
    what: str,
) -> Drawn:
    """Call ``attempt(rng, k)`` for k = 0, 1, ... until it returns a demonstration (or a pair) that passed
    its checks, drawing from :func:`demonstration_rng`; InvalidInput after
    :data:`studio.tasks.teacher.MAX_ATTEMPTS` draws."""
    rng = demonstration_rng(seed, index)
    for k in range(MAX_ATTEMPTS):
        demo = attempt(rng, k)
        if demo is not None:
            return demo
    raise InvalidInput(
        f"robot: no feasible {what} demonstration {index} (seed {seed}) in {MAX_ATTEMPTS} draws; the task's "
        "geometry is set for the HOAP arms",
        field="robot",
    )
