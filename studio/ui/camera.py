"""A camera that frames what matters: the robot's upper body, the teaching arm and the table's objects.

:func:`frame_points` puts the camera on a direction from the points' centre, just far enough that every
point lies inside the image (with a margin), left of the control panel that floats over its right side.
:class:`Camera` gives one browser the views Reset (front and to the teaching arm's side, from above),
Front, Side and Top, and keeps its camera above the table top when the user turns the view.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser

VIEWS: dict[str, tuple[float, float, float]] = {
    "Reset": (1.0, -0.75, 0.75),
    "Front": (1.0, 0.0, 0.3),
    "Side": (0.25, -1.0, 0.3),
    "Top": (0.2, 0.0, 1.0),
}
"""Direction from the framed points' centre to the camera, for the right arm (y mirrored for the left)."""
MARGIN = 1.15
"""The framed points fill at most 1 / MARGIN of the image's width and height."""
ABOVE_TABLE = 0.05
"""The camera stays at least this high above the table top [m]."""
DEFAULT_FOV, DEFAULT_ASPECT = np.radians(50.0), 1.6
"""Vertical field of view and width / height before the browser has reported its own."""
PANEL_WIDTH = 340.0
"""Width [px] of the control panel floating over the image's right side (viser's, with its margin)."""
PANEL_FROM = 900.0
"""Image width [px] from which the panel floats over the image (narrower: it sits below it)."""


def frame_points(
    points: np.ndarray,
    direction: np.ndarray,
    fov: float,
    aspect: float,
    margin: float = MARGIN,
    free: tuple[float, float] = (-1.0, 1.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and look-at point (each (3,)) that show every point of ``points`` (N, 3).

    The camera looks along ``direction`` (z up) at the smallest distance D for which each point p, at depth
    D + z_p and offsets x_p (right), y_p (up) from the centre of the points' bounding box, has
    |x_p - c z_p| <= h (D + z_p) and |y_p| <= (D + z_p) tan(fov / 2) / margin: the points fill the part
    ``free`` = (left, right) of the image's width (-1 and 1 its edges; the rest is under the panel), of
    centre c = T (left + right) / 2 and half-width h = T (right - left) / 2, T = aspect tan(fov / 2) /
    margin. The camera and its look-at point are moved sideways by -c D, so the centre shows at c.
    """
    points = np.asarray(points, float).reshape(-1, 3)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    back = np.asarray(direction, float) / np.linalg.norm(direction)
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    q = points - centre
    x, y, z = q @ right, q @ up, q @ forward
    left, right_edge = free
    if not -1.0 <= left < right_edge <= 1.0:
        raise ValueError(f"free: {free}; expected -1 <= left < right <= 1")
    ty = np.tan(0.5 * fov) / margin
    tx = aspect * np.tan(0.5 * fov) / margin
    c, h = 0.5 * tx * (left + right_edge), 0.5 * tx * (right_edge - left)
    distance = float(np.max(np.concatenate([np.abs(x - c * z) / h - z, np.abs(y) / ty - z, [0.2]])))
    look_at = centre - c * distance * right
    return look_at + distance * back, look_at


def free_width(image_width: float) -> tuple[float, float]:
    """The part of the image's width (-1 to 1) not under the control panel, for an image ``image_width``
    pixels wide."""
    if image_width < PANEL_FROM:
        return (-1.0, 1.0)
    return (-1.0, 1.0 - 2.0 * PANEL_WIDTH / image_width)


def above_table(position: np.ndarray, table_height: float) -> np.ndarray | None:
    """``position`` lifted to :data:`ABOVE_TABLE` over the table top, or None when it is already there."""
    floor = table_height + ABOVE_TABLE
    if position[2] >= floor:
        return None
    return np.array([position[0], position[1], floor])


class Camera:
    """The views of one browser's camera.

    Parameters
    ----------
    client : viser.ClientHandle
    points : callable
        ``points() -> (N, 3)``: what to frame now (the robot's upper body, the arm, the objects).
    side : {"left", "right"}
        The teaching arm: Reset and Side look from its side.
    table_height : float
        The table top's height [m]; the camera never goes below it.
    """

    def __init__(self, client: viser.ClientHandle, points: Any, side: str, table_height: float) -> None:
        self.client, self.points, self.table_height = client, points, table_height
        self.mirror = np.array([1.0, 1.0 if side == "right" else -1.0, 1.0])
        client.camera.on_update(self._keep_above_table)

    def _lens(self) -> tuple[float, float, tuple[float, float]]:
        try:
            camera = self.client.camera
            width, height = float(camera.image_width), max(1.0, float(camera.image_height))
            return float(camera.fov), width / height, free_width(width)
        except AssertionError:  # the browser has not reported its camera yet
            return DEFAULT_FOV, DEFAULT_ASPECT, (-1.0, 1.0)

    def show(self, view: str = "Reset") -> None:
        """Point the camera along :data:`VIEWS` ``[view]`` at everything :attr:`points` gives, in the part of
        the image the panel leaves free."""
        fov, aspect, free = self._lens()
        direction = np.asarray(VIEWS[view]) * self.mirror
        position, look_at = frame_points(self.points(), direction, fov, aspect, free=free)
        camera = self.client.camera
        with self.client.atomic():
            camera.up_direction = (0.0, 0.0, 1.0)
            camera.position = position  # moves the look-at point along: set it after
            camera.look_at = look_at

    def _keep_above_table(self, camera: viser.CameraHandle) -> None:
        lifted = above_table(np.asarray(camera.position, float), self.table_height)
        if lifted is not None:
            look_at = np.asarray(camera.look_at, float).copy()
            camera.position = lifted
            camera.look_at = np.array([look_at[0], look_at[1], max(look_at[2], self.table_height)])
