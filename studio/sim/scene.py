"""Objects on the table: box, obstacle, target dot and forbidden volume (thesis 4.6, appendix A).

A :class:`Scene` is an immutable collection of :class:`SceneObject` with unique names
(:mod:`studio.sim.objects`, re-exported here); :func:`place` checks an object against a robot: its
footprint lies on the table top (``robot.table_bounds``), boxes, obstacles and dots rest on the table (their
height is snapped to it), and it keeps :data:`CLEARANCE` from the collision geoms of the robot's body (torso,
head, everything but the arms, which move) at its home pose, measured with MuJoCo's ``mj_geomDistance`` on the
object's bounding box. :class:`studio.sim.world.World` checks the arms against the objects at its initial
pose.

:func:`add_to_spec` turns the objects into MuJoCo mocap bodies, so an object moves during a run by setting
``mocap_pos`` without recompiling. A box is open-topped (a floor and four thin walls) so the hand can reach
into it from above; an obstacle is a solid box; dots and forbidden volumes are visual only (no collision).
"""

from __future__ import annotations

import threading
from dataclasses import replace
from typing import Any

import mujoco
import numpy as np

from studio.exceptions import SceneError
from studio.sim.objects import KINDS, RESTING, SIZE_RANGE, Kind, Scene, SceneObject

__all__ = [
    "CLEARANCE", "KINDS", "RESTING", "SIZE_RANGE", "WALL", "Kind", "Scene", "SceneObject", "add_to_spec",
    "arm_bodies", "body_name", "place", "place_object", "robot_collision_geoms",
]  # fmt: skip
CLEARANCE = 0.01
"""Minimal distance between an object and the robot's collision geometry at home [m]."""
WALL = 0.004
"""Thickness of a box's floor and walls [m]."""
_COLOURS = {
    "box": (0.72, 0.52, 0.30, 1.0),
    "obstacle": (0.45, 0.45, 0.50, 1.0),
    "dot": (0.85, 0.15, 0.15, 1.0),
    "forbidden": (0.90, 0.20, 0.20, 0.25),
}


class _Probe:
    """A copy of a robot's scene with one movable box geom, for distance queries at the home pose."""

    def __init__(self, robot: Any) -> None:
        spec = mujoco.MjSpec.from_file(str(robot.scene_file))
        body = spec.worldbody.add_body(name="studio_probe", mocap=True)
        body.add_geom(
            name="studio_probe", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01] * 3, contype=0, conaffinity=0
        )
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.data.qpos[: len(robot.home)] = robot.home
        self.geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "studio_probe")
        arms = {b for arm in robot.arms.values() for b in arm_bodies(self.model, arm.joint_names[0])}
        self.robot_geoms = [
            g for g in robot_collision_geoms(self.model) if self.model.geom_bodyid[g] not in arms
        ]
        self.lock = threading.Lock()

    def nearest(self, position: np.ndarray, size: np.ndarray) -> tuple[float, str]:
        """Distance [m] from the box (centre, full size) to the closest robot geom, and that geom's body."""
        m, d = self.model, self.data
        with self.lock:
            m.geom_size[self.geom] = size / 2.0
            m.geom_rbound[self.geom] = float(np.linalg.norm(size / 2.0))
            m.geom_aabb[self.geom] = np.concatenate([np.zeros(3), size / 2.0])
            d.mocap_pos[m.body_mocapid[m.geom_bodyid[self.geom]]] = position
            mujoco.mj_kinematics(m, d)
            best, body = np.inf, ""
            for g in self.robot_geoms:
                distance = mujoco.mj_geomDistance(m, d, self.geom, int(g), 1.0, None)
                if distance < best:
                    best, body = (
                        distance,
                        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or "",
                    )
        return float(best), body


def robot_collision_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the collision geoms of bodies in a kinematic tree that has joints (the robot, not the table)."""
    moving_roots = {int(model.body_rootid[model.jnt_bodyid[j]]) for j in range(model.njnt)}
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    roots = model.body_rootid[model.geom_bodyid]
    return np.flatnonzero(collides & np.isin(roots, list(moving_roots)))


def arm_bodies(model: mujoco.MjModel, first_joint: str) -> list[int]:
    """Ids of the body moved by joint ``first_joint`` and of all its descendants."""
    root = int(model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, first_joint)])
    bodies = [root]
    for b in range(root + 1, model.nbody):
        if int(model.body_parentid[b]) in bodies:
            bodies.append(b)
    return bodies


_PROBES: dict[str, _Probe] = {}
_PROBES_LOCK = threading.Lock()


def _probe(robot: Any) -> _Probe:
    with _PROBES_LOCK:
        if robot.name not in _PROBES:
            _PROBES[robot.name] = _Probe(robot)
        return _PROBES[robot.name]


def place(scene: Scene, robot: Any) -> Scene:
    """Check every object of ``scene`` against ``robot`` and return the scene with resting heights snapped.

    Raises :class:`SceneError` naming the object and the reason: footprint off the table top, forbidden
    volume below the table, or closer than :data:`CLEARANCE` to the robot's body (not its arms) at home.
    """
    return Scene(tuple(place_object(o, robot) for o in scene))


def place_object(obj: SceneObject, robot: Any) -> SceneObject:
    """Validate one object against ``robot`` (see :func:`place`) and return it snapped onto the table."""
    (x_min, x_max), (y_min, y_max) = robot.table_bounds
    low, high = obj.position - obj.half_size, obj.position + obj.half_size
    if low[0] < x_min or high[0] > x_max or low[1] < y_min or high[1] > y_max:
        raise SceneError(
            f"position: object {obj.name!r} footprint x [{low[0]:.3f}, {high[0]:.3f}], y [{low[1]:.3f}, "
            f"{high[1]:.3f}] m is off the table top x [{x_min:.3f}, {x_max:.3f}], "
            f"y [{y_min:.3f}, {y_max:.3f}]",
            field="position",
        )
    position = obj.position.copy()
    if obj.kind in RESTING:
        position[2] = robot.table_height + obj.half_size[2]
    elif position[2] < robot.table_height:
        raise SceneError(
            f"position: forbidden volume {obj.name!r} centre z {position[2]:.3f} m is below the table top "
            f"({robot.table_height:.3f} m)",
            field="position",
        )
    distance, body = _probe(robot).nearest(position, obj.size)
    if distance < CLEARANCE:
        raise SceneError(
            f"position: object {obj.name!r} overlaps the robot ({body}) at home: distance {distance:.3f} m, "
            f"at least {CLEARANCE} m needed",
            field="position",
        )
    return replace(obj, position=position)


def body_name(name: str) -> str:
    """Name of the MuJoCo mocap body of object ``name``."""
    return f"object_{name}"


def add_to_spec(scene: Scene, spec: mujoco.MjSpec, *, contype: int = 1, conaffinity: int = 1) -> None:
    """Add each object to ``spec`` as a mocap body named :func:`body_name` (geoms ``<body>_<part>``).

    Boxes and obstacles get ``contype``/``conaffinity`` so they collide with the robot; dots and forbidden
    volumes are visual only.
    """
    box = mujoco.mjtGeom.mjGEOM_BOX
    for obj in scene:
        body = spec.worldbody.add_body(name=body_name(obj.name), pos=obj.position.tolist(), mocap=True)
        rgba = list(_COLOURS[obj.kind])
        hx, hy, hz = obj.half_size
        if obj.kind == "obstacle":
            parts = {"solid": ((0, 0, 0), (hx, hy, hz))}
        elif obj.kind == "box":
            w = min(WALL, hx / 2, hy / 2, hz / 2) / 2  # half thickness
            parts = {
                "floor": ((0, 0, -hz + w), (hx, hy, w)),
                "wall_px": ((hx - w, 0, 0), (w, hy, hz)),
                "wall_nx": ((-hx + w, 0, 0), (w, hy, hz)),
                "wall_py": ((0, hy - w, 0), (hx - 2 * w, w, hz)),
                "wall_ny": ((0, -hy + w, 0), (hx - 2 * w, w, hz)),
            }
        else:
            shape = mujoco.mjtGeom.mjGEOM_CYLINDER if obj.kind == "dot" else box
            size = (min(hx, hy), hz, 0) if obj.kind == "dot" else (hx, hy, hz)
            body.add_geom(
                name=f"{body_name(obj.name)}_{obj.kind}",
                type=shape,
                size=size,
                rgba=rgba,
                contype=0,
                conaffinity=0,
                group=2,
            )
            continue
        for part, (pos, half) in parts.items():
            body.add_geom(
                name=f"{body_name(obj.name)}_{part}",
                type=box,
                pos=pos,
                size=half,
                rgba=rgba,
                contype=contype,
                conaffinity=conaffinity,
                group=0,
                friction=[0.8, 0.005, 0.0001],
            )
