"""Objects on the table and the scene they make: box, obstacle, target dot, forbidden volume (4.6, app. A).

A :class:`Scene` is an immutable collection of :class:`SceneObject` with unique names. Construction checks
what needs no robot (names, kinds, finite numbers, sizes); placing a scene on a robot's table is
:func:`studio.sim.scene.place`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from studio.exceptions import NotFound, SceneError

Kind = Literal["box", "obstacle", "dot", "forbidden"]
KINDS: tuple[str, ...] = ("box", "obstacle", "dot", "forbidden")
RESTING: tuple[str, ...] = ("box", "obstacle", "dot")
"""Kinds that rest on the table top (their z is snapped to it)."""
SIZE_RANGE = (0.005, 0.3)
"""Accepted full extent of an object along each axis [m] (open interval)."""
SCHEMA_VERSION = 1
_NAME = re.compile(r"^[A-Za-z0-9_-]{1,32}$")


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
