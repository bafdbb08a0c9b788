"""What the owner's hands do in the 3-D view: drag the robot's hand, place, move, resize and delete objects.

Kinesthetic teaching (4.6): a position-only gizmo on the hand; grabbing it starts a demonstration, letting
go stores it ("Record each drag"), and every update is only written as the drag target (the live worker
steps the simulation). Objects: a click on the table places the chosen kind where the ray meets the table
top; each object has its own gizmo; while one is dragged the plan is recomputed from its latest position,
and on release the scene is stored and the task reproduced.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from studio.exceptions import SceneError
from studio.sim.robot import load_robot
from studio.sim.scene import SceneObject

if TYPE_CHECKING:
    from studio.ui.view import ClientView

HANDLE = "/teach/hand"
OBJECT_HANDLES = "/teach/objects"
DEFAULT_SIZES = {
    "box": (0.12, 0.12, 0.03),
    "obstacle": (0.05, 0.05, 0.16),
    "dot": (0.03, 0.03, 0.006),
    "forbidden": (0.10, 0.10, 0.10),
}
"""Size [m] of a newly placed object of each kind."""
HAND_GIZMO = 0.12
"""Size of the hand's gizmo [m]: the biggest handle in the view, the one to grab first."""
OBJECT_GIZMO = 0.045
"""Size of an object's gizmo [m], drawn at the object's side so it never hides the hand's."""
GIZMO_GAP = 0.03
"""Gap between an object's side and its gizmo [m]."""


def gizmo_offset(obj: SceneObject) -> np.ndarray:
    """Where an object's gizmo sits relative to its centre [m]: beside it, on the camera's side (-y)."""
    return np.array([0.0, -(float(obj.size[1]) / 2 + GIZMO_GAP), 0.0])


def ray_on_table(origin: np.ndarray, direction: np.ndarray, height: float) -> np.ndarray | None:
    """Where the ray ``origin + s direction`` (s > 0) meets the plane z = ``height``, or None."""
    if direction[2] >= -1e-9:
        return None
    s = (height - origin[2]) / direction[2]
    return None if s <= 0 else origin + s * direction


class Teaching:
    """The owner's gizmos and scene clicks for one :class:`~studio.ui.view.ClientView`."""

    def __init__(self, view: ClientView) -> None:
        self.view = view
        self.client: viser.ClientHandle = view.client
        self.session, self.live = view.session, view.live
        self.held = False
        self.auto_started = False
        self.objects: dict[str, viser.TransformControlsHandle] = {}
        with self.session.lock:
            hand = self.session.world().hand_position()
        self.handle = self.client.scene.add_transform_controls(
            HANDLE, scale=HAND_GIZMO, position=hand, disable_rotations=True, depth_test=False, line_width=3.0
        )
        self.handle.on_update(self._on_hand)
        self.client.scene.on_click()(view.guarded(self._on_click))

    # --- the hand --------------------------------------------------------------------------------------
    async def _on_hand(self, event: viser.TransformControlsEvent) -> None:
        position = np.array(event.target.position, dtype=float)  # a copy: follow() rewrites it in place
        if event.phase == "start":
            self.held = True
            auto = self.view.controls["auto_record"].value and not self.view.recording
            self.auto_started = bool(auto)
            if auto:
                self.live.command(self.view.guarded(self.session.start_recording))
        self.live.drag_to(position)
        if event.phase == "end":
            self.held = False
            self.live.let_go()
            if self.auto_started:
                self.auto_started = False
                self.live.command(self.view.guarded(self.session.stop_recording))

    def follow(self, hand: np.ndarray) -> None:
        """Keep the handle on the hand while nobody holds it."""
        if not self.held:
            self.handle.position = hand

    # --- objects -----------------------------------------------------------------------------------------
    def objects_changed(self, objects: list[SceneObject]) -> None:
        """One gizmo per object (rebuilt when the scene changes)."""
        self.client.scene.remove_by_name(OBJECT_HANDLES)
        self.objects = {}
        for obj in objects:
            handle = self.client.scene.add_transform_controls(
                f"{OBJECT_HANDLES}/{obj.name}", scale=OBJECT_GIZMO, position=obj.position + gizmo_offset(obj),
                disable_rotations=True, depth_test=False, line_width=2.0,
            )  # fmt: skip
            handle.on_update(self._on_object(obj.name, gizmo_offset(obj)))
            self.objects[obj.name] = handle

    def _on_object(self, name: str, offset: np.ndarray) -> Callable[[viser.TransformControlsEvent], Any]:
        async def moved(event: viser.TransformControlsEvent) -> None:
            position = np.array(event.target.position, dtype=float) - offset
            scene = self.session.scene
            if name not in scene:
                return
            moved_scene = scene.moved(name, position)
            self.view.move_object(name, position)
            self.live.request_preview(moved_scene)
            if event.phase == "end":
                self.live.command(self.view.guarded(lambda: self.commit_move(name, position)))

        return moved

    def commit_move(self, name: str, position: np.ndarray) -> None:
        """Store the moved object and, with a trained model, reproduce in the new scene."""
        objects = [o.to_dict() for o in self.session.scene]
        for o in objects:
            if o["name"] == name:
                o["position"] = position.tolist()
        try:
            self.session.set_scene(objects)
        except SceneError as error:  # refused: the object goes back where the session keeps it
            kept = self.session.scene[name]
            self.view.move_object(name, kept.position)
            if name in self.objects:
                self.objects[name].position = tuple(kept.position + gizmo_offset(kept))
            self.live.request_preview(self.session.scene)
            raise SceneError(f"{error} The {name} went back where it was.", field=error.field) from None
        if self.session.model is not None:
            self.view.actions.reproduce()

    def _on_click(self, event: viser.SceneClickEvent) -> None:
        kind = self.view.place_kind()
        if kind is None:
            return
        robot = load_robot(self.session.robot)
        point = ray_on_table(
            np.asarray(event.ray_origin), np.asarray(event.ray_direction), robot.table_height
        )
        (x0, x1), (y0, y1) = robot.table_bounds
        if point is None or not (x0 <= point[0] <= x1 and y0 <= point[1] <= y1):
            raise SceneError("place: click on the table top to place an object", field="position")
        size = np.asarray(DEFAULT_SIZES[kind])
        half = size[:2] / 2  # the whole footprint on the table, as near the click as it fits
        point[:2] = np.clip(point[:2], [x0 + half[0], y0 + half[1]], [x1 - half[0], y1 - half[1]])
        names = set(self.session.scene.names)
        name = (
            kind
            if kind not in names
            else next(f"{kind}{k}" for k in range(2, 100) if f"{kind}{k}" not in names)
        )
        position = point + [0.0, 0.0, size[2] / 2]
        objects = [o.to_dict() for o in self.session.scene]
        objects.append(SceneObject(name, kind, position, size).to_dict())
        self.session.set_scene(objects)
        self.view.select_object(name)

    def remove(self) -> None:
        self.client.scene.remove_by_name(HANDLE)
        self.client.scene.remove_by_name(OBJECT_HANDLES)
