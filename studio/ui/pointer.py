"""Where a mouse drag in the 3-D view puts the hand or an object: pure geometry on the cursor's ray.

Viser reports a node drag as the grabbed point and the cursor's point on a plane through the grabbed point,
parallel to the screen (``SceneNodeDragEvent.start_position``/``end_position``). The hand follows that plane
(free 3-D: turn the view to move it in depth), except over a box's opening, where it drops to the height
at which the task's success test counts the box as reached (a newcomer drops the hand on the box and it
goes there). An object slides on the horizontal plane through its grabbed point, so it stays on the table.
"""

from __future__ import annotations

import numpy as np

from studio.arm.setup import ENTRY_MARGIN
from studio.sim.scene import Scene
from studio.tasks.teacher import GOAL_HEIGHT

DROP_HEIGHT = GOAL_HEIGHT
"""Height of the hand over a box's rim when it is dropped on the box [m]: the box task's goal (4.6), inside
the success test's band."""
TABLE_CLEARANCE = 0.02
"""The hand's target stays this far above the table top [m] (the plane never pulls it through the table)."""


def ray_on_table(origin: np.ndarray, direction: np.ndarray, height: float) -> np.ndarray | None:
    """Where the ray ``origin + s direction`` (s > 0) meets the plane z = ``height``, or None."""
    if direction[2] >= -1e-9:
        return None
    s = (height - origin[2]) / direction[2]
    return None if s <= 0 else origin + s * direction


def over_box(camera: np.ndarray, cursor: np.ndarray, scene: Scene) -> np.ndarray | None:
    """The drop point over the opening of the box the cursor points at, or None.

    The ray from the ``camera`` position through ``cursor`` (3,) [m] meets the plane :data:`DROP_HEIGHT`
    above a box's rim inside its footprint (shrunk by the success test's margin): that point.
    """
    direction = np.asarray(cursor, float) - np.asarray(camera, float)
    for box in (o for o in scene if o.kind == "box"):
        height = box.position[2] + box.half_size[2] + DROP_HEIGHT
        point = ray_on_table(np.asarray(camera, float), direction, height)
        margin = box.half_size[:2] - ENTRY_MARGIN
        if point is not None and np.all(np.abs(point[:2] - box.position[:2]) <= margin):
            return point
    return None


def hand_target(
    camera: np.ndarray,
    grabbed: np.ndarray,
    hand: np.ndarray,
    cursor: np.ndarray,
    scene: Scene,
    table_height: float,
) -> np.ndarray:
    """Where the hand is pulled (3,) [m] while the mouse holds it.

    Parameters
    ----------
    camera : ndarray of shape (3,)
        The camera position.
    grabbed, hand : ndarray of shape (3,)
        The grabbed point and the hand at the start of the drag.
    cursor : ndarray of shape (3,)
        The cursor on the screen-parallel plane through ``grabbed``.
    scene : Scene
    table_height : float
        The table top's height [m]; the target stays :data:`TABLE_CLEARANCE` above it.
    """
    dropped = over_box(camera, cursor, scene)
    target = (
        dropped
        if dropped is not None
        else np.asarray(hand, float) + (np.asarray(cursor, float) - np.asarray(grabbed, float))
    )
    return np.array([target[0], target[1], max(target[2], table_height + TABLE_CLEARANCE)])


def slide_on_table(
    camera: np.ndarray, grabbed: np.ndarray, centre: np.ndarray, cursor: np.ndarray
) -> np.ndarray:
    """An object's new centre (3,) [m]: the cursor's ray on the horizontal plane of the ``grabbed`` point,
    moved by the grabbed point's offset from the object's ``centre`` at the start of the drag (its height
    kept). The centre stays put when the ray runs above the horizon."""
    grabbed, centre = np.asarray(grabbed, float), np.asarray(centre, float)
    hit = ray_on_table(np.asarray(camera, float), np.asarray(cursor, float) - camera, float(grabbed[2]))
    if hit is None:
        return centre.copy()
    moved = centre + (hit - grabbed)
    return np.array([moved[0], moved[1], centre[2]])
