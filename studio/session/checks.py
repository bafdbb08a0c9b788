"""Validation of the arguments of a session's commands; each check names the field and what it accepts."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput, StudioError
from studio.sim.contacts import part_words
from studio.sim.robot import Arm
from studio.sim.scene import Scene, body_name

KIND_WORDS = {
    "box": "the box",
    "obstacle": "the obstacle",
    "dot": "the dot",
    "forbidden": "the forbidden zone",
}
"""An object's kind as the learner calls it."""
_AT_START = re.compile(r"touches (\S+) at the start posture")


def check_choice(value: object, options: Sequence[object], name: str) -> None:
    """:class:`InvalidInput` unless ``value`` is one of ``options``."""
    if value not in options:
        raise InvalidInput(f"{name}: {value!r}, expected one of {list(options)}", field=name)


def check_integer(value: object, name: str, low: int, high: int | None = None) -> int:
    """``value`` if it is an integer (not a bool) in ``[low, high]`` (``high`` None: ``>= low``)."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int)
        or value < low
        or (high is not None and value > high)
    ):
        accepted = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise InvalidInput(f"{name}: {value!r}, expected an integer {accepted}", field=name)
    return value


def check_components(components: int | str) -> int | str:
    """The number of Gaussians K of each frame's GMM: 1..10, or "auto" (chosen by BIC, 3.21)."""
    if components != "auto" and (
        isinstance(components, bool) or not isinstance(components, int) or not 1 <= components <= 10
    ):
        raise InvalidInput(f"components: {components!r}, expected 1..10 or 'auto'", field="components")
    return components


def check_alphas(alphas: Sequence[float]) -> tuple[float, ...]:
    """alpha_1..3 of the cost (3.29), normalised to sum to 1; each >= 0, not all 0."""
    a = np.asarray(alphas, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0) or a.sum() <= 0:
        raise InvalidInput("alphas: 3 numbers >= 0 (alpha_1..3), not all 0", field="alphas")
    return tuple(a / a.sum())


def start_angles(start: Mapping[str, Any] | None, arm: Arm) -> np.ndarray | None:
    """The start posture ``{"joint_angles": (n,)}`` [rad] of ``arm``, within its limits; None if not given."""
    if not start or start.get("joint_angles") is None:
        return None
    q = np.asarray(start["joint_angles"], dtype=float)
    if q.shape != (arm.n,) or not np.all(np.isfinite(q)):
        raise InvalidInput(f"start.joint_angles: {arm.n} finite angles [rad]", field="start.joint_angles")
    if np.any(q < arm.lower) or np.any(q > arm.upper):
        raise InvalidInput(
            f"start.joint_angles: outside [{np.round(arm.lower, 3).tolist()}, "
            f"{np.round(arm.upper, 3).tolist()}] rad",
            field="start.joint_angles",
        )
    return q


def contact_words(touching: str, scene: Scene) -> tuple[str, str]:
    """A contact ``"<arm geom>/<other geom>"`` in the learner's words: what is touched ("the obstacle
    'wall'", "the table", "the robot's chest") and the arm's part ("right hand")."""
    mine, _, other = touching.partition("/")
    part = part_words(mine.removesuffix("_collision"))
    thing = next(
        (f"{KIND_WORDS.get(o.kind, 'the ' + o.kind)} {o.name!r}" for o in scene
         if other.startswith(f"{body_name(o.name)}_")),
        None,
    )  # fmt: skip
    if thing is None:
        robot_part = part_words(other.removesuffix("_collision"))
        thing = "the table" if other.startswith(("table", "floor")) else f"the robot's {robot_part}"
    return thing, part


def start_refusal(touching: str, scene: Scene) -> InvalidInput:
    """The refusal of a start posture at which the arm touches something (``touching``: a contact of
    :func:`contact_words`), in plain words that say what to do."""
    thing, part = contact_words(touching, scene)
    other = touching.partition("/")[2]
    movable = any(other.startswith(f"{body_name(o.name)}_") for o in scene)
    move = "move it, or start elsewhere" if movable else "start elsewhere"
    return InvalidInput(
        f"start: {thing} is where the {part} starts: {move} (New start in the studio, another "
        "start.joint_angles in the API)",
        field="start",
    )


def plain_start_error(error: StudioError, scene: Scene) -> StudioError:
    """``error`` in plain words when it is the simulation's refusal of a start posture in contact
    (``"the arm touches <arm geom>/<other geom> at the start posture"``), else ``error`` itself."""
    found = _AT_START.search(str(error))
    return error if found is None else start_refusal(found.group(1), scene)
