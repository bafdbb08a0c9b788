"""Demonstrations: what the robot recorded while a person moved its arm (thesis 3.4.2, 4.6).

A :class:`Demonstration` holds the three data sets of section 3.4.1: the joint angles, the Cartesian hand
path and the objects' positions, from which the hand-object relation y = x - o (3.29) is computed. It also
holds the joint speeds and the binary open/close command h of the hand (table 3.1). Arrays are read-only.
Its files are :mod:`studio.demos.files`'.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from studio.exceptions import DemonstrationError

MIN_SAMPLES = 10
MIRROR_SIGNS: Mapping[str, tuple[float, ...]] = MappingProxyType(
    {"hoap3": (1.0, -1.0, -1.0, 1.0), "hoap2": (1.0, -1.0, -1.0, 1.0), "robota2": (1.0, 1.0, 1.0, 1.0)}
)
"""Default joint-sign vectors for :meth:`Demonstration.mirror`: on the HOAP arms shoulder roll and yaw flip
(same axes on both arms); Robota II mirrors its axes, so its angles keep their signs."""
_NAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
_SIDES = ("left", "right")


def _frozen(value: npt.ArrayLike, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """Copy ``value`` to a read-only float array, checking its shape (None = any) and finiteness."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise DemonstrationError(f"{name}: not a numeric array ({error})", field=name) from None
    if array.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, array.shape, strict=True)
    ):
        expected = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise DemonstrationError(f"{name}: shape {array.shape}, expected {expected}", field=name)
    if not np.all(np.isfinite(array)):
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise DemonstrationError(f"{name}: non-finite value at index {index}", field=name)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One recorded demonstration, sampled at times ``t``.

    Parameters
    ----------
    t : array of shape (T,)
        Time [s], strictly increasing, T >= 10.
    joint_names : tuple of str
        The arm's joints, in the column order of ``joint_angles``.
    joint_angles, joint_velocities : arrays of shape (T, n)
        Measured joint angles [rad] and speeds [rad/s] (the theta of (3.29)).
    hand_path : array of shape (T, 3)
        Hand position x in the world frame [m].
    gripper : array of shape (T,)
        Binary hand command h (table 3.1): 1 = closed, 0 = open.
    objects : mapping of str to arrays of shape (T, 3)
        Object positions o in the world frame [m].
    robot, arm : str
        Robot name and arm side ("left" or "right").
    meta : mapping
        JSON-safe provenance (seed, index, source, transforms applied, ...).
    """

    t: np.ndarray
    joint_names: tuple[str, ...]
    joint_angles: np.ndarray
    joint_velocities: np.ndarray
    hand_path: np.ndarray
    gripper: np.ndarray
    objects: Mapping[str, np.ndarray]
    robot: str
    arm: str
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        t = _frozen(self.t, "t", (None,))
        if t.shape[0] < MIN_SAMPLES:
            raise DemonstrationError(f"t: {t.shape[0]} samples, at least {MIN_SAMPLES} needed", field="t")
        steps = np.diff(t)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            raise DemonstrationError(f"t: not strictly increasing at index {k + 1}", field="t")
        count = t.shape[0]
        names = tuple(self.joint_names)
        if not names or not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(names):
            raise DemonstrationError("joint_names: need unique non-empty strings", field="joint_names")
        n = len(names)
        set_(self, "t", t)
        set_(self, "joint_names", names)
        set_(self, "joint_angles", _frozen(self.joint_angles, "joint_angles", (count, n)))
        set_(self, "joint_velocities", _frozen(self.joint_velocities, "joint_velocities", (count, n)))
        set_(self, "hand_path", _frozen(self.hand_path, "hand_path", (count, 3)))
        gripper = _frozen(self.gripper, "gripper", (count,))
        if not np.all((gripper == 0.0) | (gripper == 1.0)):
            raise DemonstrationError("gripper: values must be 0 (open) or 1 (closed)", field="gripper")
        set_(self, "gripper", gripper)
        objects = {}
        for name, path in dict(self.objects).items():
            if not isinstance(name, str) or not _NAME.match(name):
                raise DemonstrationError(
                    f"objects: name {name!r} must match {_NAME.pattern}", field="objects"
                )
            objects[name] = _frozen(path, f"objects[{name}]", (count, 3))
        set_(self, "objects", MappingProxyType(objects))
        if not isinstance(self.robot, str) or not self.robot:
            raise DemonstrationError("robot: need a non-empty robot name", field="robot")
        if self.arm not in _SIDES:
            raise DemonstrationError(f"arm: {self.arm!r}, expected one of {_SIDES}", field="arm")
        try:
            meta = json.loads(json.dumps(dict(self.meta), allow_nan=False))
        except (TypeError, ValueError) as error:
            raise DemonstrationError(f"meta: must be JSON-safe ({error})", field="meta") from None
        set_(self, "meta", MappingProxyType(meta))

    @property
    def duration(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t[-1] - self.t[0])

    def check_limits(
        self,
        lower: npt.ArrayLike,
        upper: npt.ArrayLike,
        velocity_limit: npt.ArrayLike | None = None,
        *,
        tolerance: float = 1e-9,
    ) -> None:
        """Raise :class:`DemonstrationError` if a joint leaves [lower, upper] or exceeds its speed limit."""
        bounds = {"lower": np.asarray(lower, float), "upper": np.asarray(upper, float)}
        for name, value in bounds.items():
            if value.shape != (len(self.joint_names),):
                raise DemonstrationError(f"{name}: shape {value.shape}, expected ({len(self.joint_names)},)")
        checks = [
            ("joint_angles", self.joint_angles < bounds["lower"] - tolerance, "below its lower limit"),
            ("joint_angles", self.joint_angles > bounds["upper"] + tolerance, "above its upper limit"),
        ]
        if velocity_limit is not None:
            speed = np.asarray(velocity_limit, float)
            checks.append(("joint_velocities", np.abs(self.joint_velocities) > speed + tolerance, "too fast"))
        for name, bad, what in checks:
            if np.any(bad):
                k, j = (int(i) for i in np.argwhere(bad)[0])
                raise DemonstrationError(
                    f"{name}: joint {self.joint_names[j]} {what} at sample {k} (t = {self.t[k]:.3f} s)",
                    field=name,
                )

    def hand_object(self, name: str) -> np.ndarray:
        """Hand position relative to object ``name``: y = x - o (3.29), shape (T, 3)."""
        if name not in self.objects:
            raise DemonstrationError(f"object: {name!r} not in {sorted(self.objects)}", field="object")
        return self.hand_path - self.objects[name]

    def frames(self) -> dict[str, np.ndarray]:
        """The data sets of (3.29): ``joints`` (T, n), ``hand`` (T, 3), ``object:<name>`` y = x - o (T, 3)."""
        frames = {"joints": self.joint_angles, "hand": self.hand_path}
        for name in self.objects:
            frames[f"object:{name}"] = self.hand_object(name)
        return frames

    def _with(self, transform: dict[str, Any], **changes: Any) -> Demonstration:
        meta = dict(self.meta)
        meta["transforms"] = [*meta.get("transforms", []), transform]
        return replace(self, meta=meta, **changes)

    def resample(self, T: int) -> Demonstration:
        """Linear interpolation onto ``T`` equally spaced times over the same span; h by nearest sample."""
        if isinstance(T, bool) or not isinstance(T, int | np.integer) or T < MIN_SAMPLES:
            raise DemonstrationError(f"T: {T!r}, expected an integer >= {MIN_SAMPLES}", field="T")
        t = np.linspace(self.t[0], self.t[-1], int(T))

        def lerp(values: np.ndarray) -> np.ndarray:
            return np.stack([np.interp(t, self.t, column) for column in values.T], axis=1)

        nearest = np.clip(np.searchsorted(self.t, t), 1, len(self.t) - 1)
        nearest -= (t - self.t[nearest - 1]) < (self.t[nearest] - t)
        return self._with(
            {"resample": int(T)},
            t=t,
            joint_angles=lerp(self.joint_angles),
            joint_velocities=lerp(self.joint_velocities),
            hand_path=lerp(self.hand_path),
            gripper=self.gripper[nearest],
            objects={name: lerp(path) for name, path in self.objects.items()},
        )

    def mirror(self, signs: Sequence[float] | None = None) -> Demonstration:
        """Mirror left <-> right about the robot's sagittal plane y = 0 (3.4.3: mirror imitation).

        Hand and object positions get y -> -y; joint angles and speeds are multiplied by ``signs``
        (default :data:`MIRROR_SIGNS` for the robot); joint names swap their ``l_``/``r_`` or
        ``left``/``right`` parts.
        """
        if signs is None:
            if self.robot not in MIRROR_SIGNS or len(MIRROR_SIGNS[self.robot]) != len(self.joint_names):
                raise DemonstrationError(
                    f"signs: no default for robot {self.robot!r}; give one", field="signs"
                )
            signs = MIRROR_SIGNS[self.robot]
        sign = np.asarray(signs, dtype=float)
        if sign.shape != (len(self.joint_names),) or not np.all(np.abs(sign) == 1.0):
            raise DemonstrationError(f"signs: need {len(self.joint_names)} values of +1 or -1", field="signs")
        flip = np.array([1.0, -1.0, 1.0])
        return self._with(
            {"mirror": sign.tolist()},
            joint_names=tuple(_swap_side(name) for name in self.joint_names),
            joint_angles=self.joint_angles * sign,
            joint_velocities=self.joint_velocities * sign,
            hand_path=self.hand_path * flip,
            objects={name: path * flip for name, path in self.objects.items()},
            arm="left" if self.arm == "right" else "right",
        )

    def rescale(self, factor: float, origin: npt.ArrayLike) -> Demonstration:
        """Scale hand path and objects about ``origin`` by ``factor`` (3.4.3), so y = x - o scales alike.

        Joint angles are kept: the rescaled hand path is a candidate path for the robot's IK (3.30).
        """
        if not np.isfinite(factor) or factor <= 0:
            raise DemonstrationError(f"factor: {factor!r}, expected a finite number > 0", field="factor")
        o = _frozen(origin, "origin", (3,))
        return self._with(
            {"rescale": {"factor": float(factor), "origin": o.tolist()}},
            hand_path=o + factor * (self.hand_path - o),
            objects={name: o + factor * (path - o) for name, path in self.objects.items()},
        )


def _swap_side(name: str) -> str:
    swaps = {"l_": "r_", "r_": "l_", "left": "right", "right": "left"}
    return re.sub(r"^l_|^r_|left|right", lambda m: swaps[m.group(0)], name)
