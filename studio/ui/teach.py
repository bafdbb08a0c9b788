"""What the owner's hands do in the 3-D view: drag the robot's hand, place, move, resize and delete objects.

Kinesthetic teaching (4.6): grab the robot's hand (its geoms, or the small ball on it) and move it; the hand
follows the cursor on the plane facing the screen, and dropping it on a box puts it over the box's opening
(:func:`studio.ui.pointer.hand_target`). Grabbing starts a demonstration, letting go stores it ("Record each
drag"); every update only writes the drag target (the live worker steps the simulation). The ball always
sits on the simulated hand, never where the cursor is: a faint dot shows where the cursor pulls, and when
the arm cannot get there the live worker says why (:meth:`studio.ui.view.ClientView.show_follow`).

Objects: a click on the table places the chosen kind where the ray meets the table top; an object is dragged
by itself, sliding on the table; while it moves the plan is recomputed from its latest position, and on
release the scene is stored and the task reproduced.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import viser

from studio.exceptions import SceneError
from studio.sim.robot import load_robot
from studio.sim.scene import SceneObject
from studio.ui import overlays
from studio.ui.pointer import hand_target, ray_on_table, slide_on_table
from studio.ui.view_protocol import StudioView

HANDLE = "/teach/hand"
"""The ball on the hand (the one handle of the view)."""
PULL = "/teach/pull"
"""Where the cursor pulls the hand, shown while it is held."""
HANDLE_RADIUS = 0.018
"""Radius of the ball on the hand [m] (a fixed size in the world: it does not grow when zooming in)."""
DEFAULT_SIZES = {
    "box": (0.12, 0.12, 0.03),
    "obstacle": (0.05, 0.05, 0.16),
    "dot": (0.03, 0.03, 0.006),
    "forbidden": (0.10, 0.10, 0.10),
}
"""Size [m] of a newly placed object of each kind."""


def hand_bodies(model: mujoco.MjModel, site: str) -> list[int]:
    """Ids of the body carrying the hand site ``site`` and of all its descendants (the fingers)."""
    root = int(model.site_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)])
    bodies = [root]
    for b in range(root + 1, model.nbody):
        if int(model.body_parentid[b]) in bodies:
            bodies.append(b)
    return bodies


class Teaching:
    """The owner's hand handle, object drags and scene clicks for one :class:`~studio.ui.view.ClientView`."""

    def __init__(self, view: StudioView) -> None:  # a studio.ui.view.ClientView
        self.view = view
        self.client: viser.ClientHandle = view.client
        self.session, self.live = view.session, view.live
        self.robot = load_robot(self.session.robot)
        self.held = False
        self.auto_started = False
        self._grab: tuple[np.ndarray, np.ndarray] | None = None
        self._pull: viser.IcosphereHandle | None = None
        with self.session.lock:
            self.hand = self.session.world().hand_position()
        self.handle = self.client.scene.add_icosphere(
            HANDLE, radius=HANDLE_RADIUS, color=overlays.HANDLE_COLOUR, opacity=0.6, position=self.hand,
            cast_shadow=False, receive_shadow=False,
        )  # fmt: skip
        self.handle.on_drag("left")(self._on_hand)
        model = view.robot_view.model
        for body in hand_bodies(model, view.arm.hand_site):
            for geom, node in view.robot_view.geoms.items():
                if model.geom_bodyid[geom] == body:
                    node.on_drag("left")(self._on_hand)  # type: ignore[attr-defined]
        self.client.scene.on_click()(view.guarded(self._on_click))

    # --- the hand --------------------------------------------------------------------------------------
    async def _on_hand(self, event: viser.SceneNodeDragEvent) -> None:
        cursor = np.array(event.end_position, dtype=float)
        if event.phase == "start":
            self.held = True
            self.view.panels.note.content = ""
            self._grab = (np.array(event.start_position, dtype=float), self.hand.copy())
            self._pull = self.client.scene.add_icosphere(
                PULL, radius=0.006, color=overlays.HANDLE_COLOUR, opacity=0.5, position=self.hand,
                cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
            auto = self.view.controls["auto_record"].value and not self.view.recording
            self.auto_started = bool(auto)
            if auto:
                self.live.command(self.view.guarded(self.session.start_recording))
        if self._grab is None:  # an update without its start (a reconnect): nothing to follow
            return
        grabbed, hand = self._grab
        target = hand_target(
            np.asarray(self.client.camera.position, float), grabbed, hand, cursor, self.session.scene,
            self.robot.table_height,
        )  # fmt: skip
        self.live.drag_to(target)
        if self._pull is not None:
            self._pull.position = target
        if event.phase == "end":
            self.held, self._grab, self._pull = False, None, None
            self.client.scene.remove_by_name(PULL)
            self.live.let_go()
            if self.auto_started:
                self.auto_started = False
                self.live.command(self.view.guarded(self.session.stop_recording))

    def follow(self, hand: np.ndarray) -> None:
        """Keep the ball on the hand (also while it is held: it shows where the hand is, not the cursor)."""
        self.hand = np.array(hand, dtype=float)
        self.handle.position = self.hand

    # --- objects -----------------------------------------------------------------------------------------
    def objects_changed(self, objects: list[SceneObject], nodes: dict[str, overlays.ObjectNodes]) -> None:
        """Make every object's parts draggable (called when the objects are drawn again)."""
        for obj in objects:
            frame, parts = nodes[obj.name]
            callback = self._on_object(obj.name, frame)
            for part in parts:
                part.on_drag("left")(callback)

    def _on_object(self, name: str, frame: viser.FrameHandle) -> Callable[[viser.SceneNodeDragEvent], Any]:
        grab: dict[str, np.ndarray] = {}

        async def moved(event: viser.SceneNodeDragEvent) -> None:
            scene = self.session.scene
            if name not in scene:
                return
            if event.phase == "start":
                grab["point"] = np.array(event.start_position, dtype=float)
                grab["centre"] = scene[name].position.copy()
            if "point" not in grab:
                return
            position = slide_on_table(
                np.asarray(self.client.camera.position, float), grab["point"], grab["centre"],
                np.array(event.end_position, dtype=float),
            )  # fmt: skip
            self.view.move_object(name, position)
            self.live.request_preview(scene.moved(name, position))
            if event.phase == "end":
                grab.clear()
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
            self.view.move_object(name, self.session.scene[name].position)
            self.live.request_preview(self.session.scene)
            raise SceneError(f"{error} The {name} went back where it was.", field=error.field) from None
        if self.session.model is not None:
            self.view.actions.reproduce()

    def _on_click(self, event: viser.SceneClickEvent) -> None:
        kind = self.view.place_kind()
        if kind is None:
            return
        point = ray_on_table(
            np.asarray(event.ray_origin), np.asarray(event.ray_direction), self.robot.table_height
        )
        (x0, x1), (y0, y1) = self.robot.table_bounds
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
        self.client.scene.remove_by_name(PULL)
