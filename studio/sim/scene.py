"""Objects on the table: box, obstacle, target dot and forbidden volume (thesis 4.6, appendix A).

A :class:`Scene` is an immutable collection of :class:`SceneObject` with unique names. Construction checks
what needs no robot (names, kinds, finite numbers, sizes); :func:`place` checks an object against a robot: its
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

import re
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import mujoco
import numpy as np
import numpy.typing as npt

from studio.exceptions import NotFound, SceneError

Kind = Literal["box", "obstacle", "dot", "forbidden"]
KINDS: tuple[str, ...] = ("box", "obstacle", "dot", "forbidden")
RESTING: tuple[str, ...] = ("box", "obstacle", "dot")
"""Kinds that rest on the table top (their z is snapped to it)."""
SIZE_RANGE = (0.005, 0.3)
"""Accepted full extent of an object along each axis [m] (open interval)."""
CLEARANCE = 0.01
"""Minimal distance between an object and the robot's collision geometry at home [m]."""
WALL = 0.004
"""Thickness of a box's floor and walls [m]."""
SCHEMA_VERSION = 1
_NAME = re.compile(r"^[A-Za-z0-9_-]{1,32}$")
_COLOURS = {
    "box": (0.72, 0.52, 0.30, 1.0),
    "obstacle": (0.45, 0.45, 0.50, 1.0),
    "dot": (0.85, 0.15, 0.15, 1.0),
    "forbidden": (0.90, 0.20, 0.20, 0.25),
}


def _vector(value: npt.ArrayLike, name: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise SceneError(f"{name}: {value!r} is not 3 numbers", field=name) from None
    if array.shape != (3,):
        raise SceneError(f"{name}: shape {array.shape}, expected (3,)", field=name)
    if not np.all(np.isfinite(array)):
        raise SceneError(f"{name}: {array.tolist()} has a non-finite value", field=name)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class SceneObject:
    """One object on the table.

    Parameters
    ----------
    name : str
        Unique name, 1-32 characters among letters, digits, ``_`` and ``-``.
    kind : {"box", "obstacle", "dot", "forbidden"}
        Open-topped box, solid obstacle, flat target marker, or forbidden volume V (appendix A).
    position : array of shape (3,)
        Centre in the world frame [m].
    size : array of shape (3,)
        Full extents along x, y, z [m], each in (0.005, 0.3).
    """

    name: str
    kind: Kind
    position: np.ndarray
    size: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise SceneError(f"name: {self.name!r} must match {_NAME.pattern}", field="name")
        if self.kind not in KINDS:
            raise SceneError(f"kind: {self.kind!r}, expected one of {KINDS}", field="kind")
        object.__setattr__(self, "position", _vector(self.position, "position"))
        size = _vector(self.size, "size")
        low, high = SIZE_RANGE
        if np.any(size <= low) or np.any(size >= high):
            raise SceneError(f"size: {size.tolist()} m, each extent must be in ({low}, {high})", field="size")
        object.__setattr__(self, "size", size)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SceneObject):
            return NotImplemented
        return (self.name, self.kind) == (other.name, other.kind) and bool(
            np.array_equal(self.position, other.position) and np.array_equal(self.size, other.size)
        )

    def __hash__(self) -> int:
        return hash((self.name, self.kind, tuple(self.position), tuple(self.size)))

    @property
    def half_size(self) -> np.ndarray:
        """Half extents [m], shape (3,)."""
        return self.size / 2.0

    def contains(self, point: npt.ArrayLike) -> bool:
        """Whether ``point`` lies inside the object's bounding box."""
        return bool(np.all(np.abs(np.asarray(point, float) - self.position) <= self.half_size))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {
            "name": self.name,
            "kind": self.kind,
            "position": self.position.tolist(),
            "size": self.size.tolist(),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SceneObject:
        """Inverse of :meth:`to_dict`; a missing key raises :class:`SceneError` naming it."""
        missing = [key for key in ("name", "kind", "position", "size") if key not in data]
        if missing:
            raise SceneError(f"object: missing field(s) {missing}", field=missing[0])
        return cls(name=data["name"], kind=data["kind"], position=data["position"], size=data["size"])


@dataclass(frozen=True)
class Scene:
    """An immutable collection of objects with unique names; changes return a new Scene."""

    objects: tuple[SceneObject, ...] = field(default=())

    def __post_init__(self) -> None:
        objects = tuple(self.objects)
        if not all(isinstance(o, SceneObject) for o in objects):
            raise SceneError("objects: every item must be a SceneObject", field="objects")
        names = [o.name for o in objects]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SceneError(f"name: {duplicates} used more than once", field="name")
        object.__setattr__(self, "objects", objects)

    def __iter__(self) -> Iterator[SceneObject]:
        return iter(self.objects)

    def __len__(self) -> int:
        return len(self.objects)

    def __contains__(self, name: object) -> bool:
        return any(o.name == name for o in self.objects)

    def __getitem__(self, name: str) -> SceneObject:
        for o in self.objects:
            if o.name == name:
                return o
        raise NotFound(f"object {name!r} not in the scene; objects: {list(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    @property
    def geometry(self) -> tuple[tuple[str, str, tuple[float, ...]], ...]:
        """Names, kinds and sizes in order: what a compiled MuJoCo world depends on (positions are mocap)."""
        return tuple((o.name, o.kind, tuple(o.size.tolist())) for o in self.objects)

    def with_object(self, obj: SceneObject) -> Scene:
        """Add ``obj``, or replace the object of the same name."""
        if obj.name in self:
            return Scene(tuple(obj if o.name == obj.name else o for o in self.objects))
        return Scene((*self.objects, obj))

    def without(self, name: str) -> Scene:
        """Remove object ``name`` (:class:`NotFound` if absent)."""
        self[name]
        return Scene(tuple(o for o in self.objects if o.name != name))

    def moved(self, name: str, position: npt.ArrayLike) -> Scene:
        """The same scene with object ``name`` centred at ``position``."""
        return self.with_object(replace(self[name], position=position))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form with a schema version."""
        return {"schema_version": SCHEMA_VERSION, "objects": [o.to_dict() for o in self.objects]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scene:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(data, Mapping) or data.get("schema_version") != SCHEMA_VERSION:
            raise SceneError(f"schema_version: expected {SCHEMA_VERSION}", field="schema_version")
        items = data.get("objects")
        if not isinstance(items, list) or not all(isinstance(item, Mapping) for item in items):
            raise SceneError("objects: expected a list of objects", field="objects")
        return cls(tuple(SceneObject.from_dict(item) for item in items))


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
