"""A scripted demonstrator for the box task (thesis 4.6): it drags the simulated arm as a person's hand would.

For each demonstration the teacher places the box somewhere new, sets a start posture near rest, and moves the
drag target at 50 Hz along a minimum-jerk hand path (Flash & Hogan 1985) from the start through a via-point
above the box and down onto it (the hand point ends :data:`GOAL_HEIGHT` above the rim, over the box's
centre), with a few millimetres of smooth noise, carrying the object (hand closed) and letting it go (hand
open) at the end. The 26 demonstrations of the thesis differ in start posture and box position; what they
share is that the box is reached from above ("by looming over the box").

Demonstration ``i`` of seed ``s`` draws from ``SeedSequence(s, spawn_key=(i,))`` and starts from a reset
world, so it depends on ``(s, i)`` only and the same seed gives the same files.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np

from studio.demos.demonstration import MIRROR_SIGNS, Demonstration
from studio.demos.files import save_demonstration
from studio.exceptions import DemonstrationError, InvalidInput
from studio.sim.scene import Scene, SceneObject
from studio.sim.world import World

BOX_SIZE = (0.12, 0.12, 0.03)
"""Full extents of the box [m]."""
GOAL_HEIGHT = 0.05
"""Height of the hand point above the box's rim at the end [m]: the hand looms over the box (4.6). HOAP-3's
hand is 5 cm thick and its arm reaches only 12 cm below the shoulder to the table, so the hand stays nearly
level and cannot dip below the rim without touching a wall."""
BOX_REGION = ((0.15, 0.21), (-0.24, -0.08))
"""Where the right arm's box centre is drawn, ((xmin, xmax), (ymin, ymax)) [m]; mirrored in y for the left."""
MOTION_TIME = 2.7
"""Duration of the reach [s]; the hand then opens and holds for HOLD_TIME."""
HOLD_TIME = 0.3
DRAG_RATE = 50.0
"""Rate at which the hand moves the drag target [Hz]."""
START_OFFSETS: Mapping[str, tuple[float, ...]] = MappingProxyType(
    {"hoap3": (-0.3, -0.5, 0.0, 0.0), "hoap2": (-0.3, -0.5, 0.0, 0.0), "robota2": (0.3, 0.6, 0.0, 0.0)}
)
"""Mean start posture relative to rest for the right arm [rad], per robot: the arm lifted to the side, as a
person lifts it to begin (HOAP: shoulder pitch and roll; Robota II: shoulder flexion and abduction, whose
signs run the other way); mirrored with :data:`studio.demos.demonstration.MIRROR_SIGNS` for the left arm."""
START_SPREAD = 0.15
"""Standard deviation of the start posture around its mean [rad]."""
SETTLE_TIME = 0.3
"""Time the arm settles at its start posture before recording [s]."""
NOISE = 0.003
"""Amplitude of the hand's smooth noise [m]."""
MAX_ATTEMPTS = 50


def start_offset(robot: str, side: str) -> np.ndarray:
    """:data:`START_OFFSETS` of ``robot`` for its ``side`` arm (n,) [rad]."""
    offset = np.asarray(START_OFFSETS[robot], float)
    return offset if side == "right" else offset * np.asarray(MIRROR_SIGNS[robot])


def minimum_jerk_via(
    p0: np.ndarray, via: np.ndarray, goal: np.ndarray, t_via: float, duration: float
) -> Callable:
    """Minimum-jerk path from rest at ``p0`` through ``via`` at ``t_via`` to rest at ``goal`` at ``duration``.

    Two quintics joined at the via-point with continuous velocity, acceleration, jerk and snap (the optimum of
    Flash & Hogan 1985 with one via-point). Returns ``path(t) -> (len(t), 3)``.
    """

    def rows(t: float, order: int) -> np.ndarray:
        powers = np.arange(6)
        coefficient = np.ones(6)
        for k in range(order):
            coefficient *= np.maximum(powers - k, 0)
        return coefficient * np.where(powers >= order, t ** np.maximum(powers - order, 0), 0.0)

    A, b = np.zeros((12, 12)), np.zeros((12, 3))
    t2 = duration - t_via
    equations = [
        (rows(0.0, 0), None, p0),
        (rows(0.0, 1), None, 0),
        (rows(0.0, 2), None, 0),
        (rows(t_via, 0), None, via),
        (None, rows(0.0, 0), via),
        (None, rows(t2, 0), goal),
        (None, rows(t2, 1), 0),
        (None, rows(t2, 2), 0),
    ] + [(rows(t_via, k), -rows(0.0, k), 0) for k in range(1, 5)]
    for i, (first, second, value) in enumerate(equations):
        if first is not None:
            A[i, :6] = first
        if second is not None:
            A[i, 6:] = second
        b[i] = value
    coefficients = np.linalg.solve(A, b)  # (12, 3)

    def path(t: np.ndarray) -> np.ndarray:
        t = np.clip(np.asarray(t, float), 0.0, duration)
        late = t > t_via
        tau = np.where(late, t - t_via, t)[:, None] ** np.arange(6)
        return np.where(late[:, None], tau @ coefficients[6:], tau @ coefficients[:6])

    return path


def smooth_noise(rng: np.random.Generator, t: np.ndarray, duration: float) -> np.ndarray:
    """A few millimetres of low-frequency tremor, vanishing at the start and the end, shape (len(t), 3)."""
    frequency = rng.uniform(0.4, 1.6, size=(3, 3))
    phase = rng.uniform(0.0, 2 * np.pi, size=(3, 3))
    wave = np.sin(2 * np.pi * frequency[None] * t[:, None, None] + phase[None]).sum(axis=2) / 3.0
    window = np.sin(np.pi * np.clip(t / duration, 0.0, 1.0)) ** 2
    return NOISE * wave * window[:, None]


def _inside(point: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    return bool(np.all(np.abs(point[:2] - centre[:2]) <= half[:2]))


def _plan(
    world: World, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, Callable, np.ndarray] | None:
    """Draw a box position and a start posture; return (box centre, q0, path, via) or None if unsuitable."""
    robot, arm = world.robot, world.arm
    sign = 1.0 if arm.side == "right" else -1.0
    (x0, x1), (y0, y1) = BOX_REGION
    centre = np.array([rng.uniform(x0, x1), sign * rng.uniform(y0, y1), 0.0])
    half = np.asarray(BOX_SIZE) / 2.0
    centre[2] = robot.table_height + half[2]
    rim = robot.table_height + BOX_SIZE[2]
    goal = np.array([centre[0], centre[1], rim + GOAL_HEIGHT])
    via = np.array([centre[0], centre[1], goal[2] + rng.uniform(0.04, 0.06)])
    q0 = np.clip(
        arm.rest + start_offset(robot.name, arm.side) + rng.normal(0.0, START_SPREAD, size=len(arm.rest)),
        arm.lower,
        arm.upper,
    )
    t_via = MOTION_TIME * rng.uniform(0.55, 0.65)
    start = arm.hand_position(q0)
    if start[2] < rim + 0.01 or _inside(start, centre, half + 0.02):
        return None
    for point in (via, goal):  # both must be reachable: check with damped least squares on the model
        q = q0.copy()
        for _ in range(100):
            x, J = arm.forward(q)
            q = np.clip(
                q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), point - x), arm.lower, arm.upper
            )
        if np.linalg.norm(arm.hand_position(q) - point) > 0.003:
            return None
    path = minimum_jerk_via(start, via, goal, t_via, MOTION_TIME)
    samples = path(np.linspace(0.0, MOTION_TIME, 200))
    for t, p in zip(np.linspace(0.0, MOTION_TIME, 200), samples, strict=True):
        over_box = _inside(p, centre, half + 0.03)
        if (t < t_via and over_box and p[2] < rim + 0.03) or (
            t >= t_via and not _inside(p, centre, half - 0.03)
        ):
            return None
    return centre, q0, path, via


def _demonstrate(world: World, seed: int, index: int) -> Demonstration:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    for attempt in range(MAX_ATTEMPTS):
        plan = _plan(world, rng)
        if plan is None:
            continue
        centre, q0, path, via = plan
        world.reset()
        world.set_object_position("box", centre)
        world.set_joint_positions(q0)
        if world.arm_contacts():
            continue
        world.set_gripper(True)
        world.step(SETTLE_TIME)
        ticks = np.arange(1, round(MOTION_TIME * DRAG_RATE) + 1) / DRAG_RATE
        targets = path(ticks) + smooth_noise(rng, ticks, MOTION_TIME)
        world.start_recording()
        for target in targets:
            world.set_target(target)
            world.step(1.0 / DRAG_RATE)
        world.set_gripper(False)
        world.step(HOLD_TIME)
        demo = world.stop_recording(
            meta={
                "source": "teacher",
                "task": "box",
                "seed": seed,
                "index": index,
                "attempt": attempt,
                "box_size": list(BOX_SIZE),
                "via_point": via.tolist(),
            }
        )
        end = demo.hand_path[-1]
        box = world.scene["box"]
        if _inside(end, box.position, box.half_size) and end[2] > box.position[2] - box.half_size[2]:
            try:
                demo.check_limits(world.arm.lower, world.arm.upper, world.arm.velocity_limit)
            except DemonstrationError:
                continue
            return demo
    raise InvalidInput(
        f"robot: no feasible box demonstration {index} for {world.robot.name} ({world.arm.side} arm) in "
        f"{MAX_ATTEMPTS} draws (BOX_REGION and START_OFFSETS set where the box lies and the hand starts)",
        field="robot",
    )


def demonstrate_box(
    count: int = 26, seed: int = 1, *, robot: str = "hoap3", arm: str = "right", world: World | None = None
) -> list[Demonstration]:
    """Record ``count`` box-task demonstrations with the scripted teacher.

    Parameters
    ----------
    count : int
        Number of demonstrations (26 in the thesis, 4.6).
    seed : int
        Seed; demonstration ``i`` depends on ``(seed, i)`` only.
    robot, arm : str
        Robot and arm, used when ``world`` is None.
    world : World, optional
        A world whose scene holds an object named ``"box"``; one is built otherwise. It is reset per demo.
    """
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 1000:
        raise InvalidInput(f"count: {count!r}, expected an integer in [1, 1000]", field="count")
    if world is None:
        sign = 1.0 if arm == "right" else -1.0
        (x0, x1), (y0, y1) = BOX_REGION
        box = SceneObject("box", "box", [(x0 + x1) / 2, sign * (y0 + y1) / 2, 0.0], BOX_SIZE)
        world = World(robot, arm, Scene((box,)))
    elif "box" not in world.scene:
        raise InvalidInput("world: its scene needs an object named 'box'", field="world")
    return [_demonstrate(world, seed, i) for i in range(count)]


def teach_box(
    robot: str = "hoap3",
    arm: str = "right",
    count: int = 26,
    seed: int = 1,
    out: str | os.PathLike[str] = "demos",
) -> list[Path]:
    """Record the box-task demonstrations and write ``out/box_<i>.npz`` + ``.json``; return the npz paths.

    Used by ``studio teach box --demos 26 --seed 1 --out DIR``.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    demos = demonstrate_box(count, seed, robot=robot, arm=arm)
    return [save_demonstration(demo, folder / f"box_{i:03d}") for i, demo in enumerate(demos)]
