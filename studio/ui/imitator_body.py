"""The imitator robot's body (3.4.1): when another robot reproduces the demonstrations through the
correspondence map, it is drawn in place of the demonstrator and plays its reproduction's joint angles.

The imitator stands where the demonstrator stood (its hand path, drawn by :mod:`studio.ui.overlays`, is in
its own world frame, which is the demonstrator's), at its own table, with the objects where it reproduced:
the scene rescaled about the shoulders to its workspace (3.4.3, ``studio.arm.imitation.imitator_scene``).
The demonstrator and its objects come back as soon as it moves (a drag, a playback) or the session does
something else (recording, training, a reproduction of its own, a new table or robot).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from studio.arm.imitation import arm_reach, imitator_scene
from studio.exceptions import StudioError
from studio.learn.correspondence import arm_length_ratio
from studio.session.job import Event
from studio.sim.robot import load_robot
from studio.sim.scene import Scene
from studio.ui import overlays, render
from studio.ui.view_protocol import StudioView

ROOT = "/imitator"
"""Scene-tree name of the imitator's body frames (``/imitator/body{b}``)."""
OBJECTS = "/imitator_objects"
"""Scene-tree name of the objects as the imitator saw them (``/imitator_objects/{name}``)."""
FRAME_RATE = 30.0
"""Pose updates per second while the reproduction plays [Hz]."""
PLAYBACK_STEP = 0.02
"""Time between samples [s] when a reproduction's ``t`` does not match its joint angles."""
MOVED = 2e-3
"""How far the demonstrator's hand must move [m] for the demonstrator to come back."""
_DEMONSTRATOR_EVENTS = frozenset(
    {"recording_started", "demonstration_recorded", "model_trained", "scene_changed", "job_started"}
)


def imitator_poses(
    robot: str, joint_names: Sequence[str], joint_angles: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """World positions (T, nbody, 3) and quaternions (T, nbody, 4; w, x, y, z) of every body of ``robot``'s
    scene model at each row of ``joint_angles`` (T, n) for the joints ``joint_names``; every other joint at
    the ``home`` keyframe."""
    loaded = load_robot(robot)
    model = loaded.mj_model
    data = mujoco.MjData(model)
    q = np.atleast_2d(np.asarray(joint_angles, dtype=float))
    if q.shape[1] != len(joint_names):
        raise ValueError(f"joint_angles: {q.shape[1]} columns for {len(joint_names)} joint names")
    address = [model.joint(name).qposadr[0] for name in joint_names]
    xpos, xquat = np.empty((len(q), model.nbody, 3)), np.empty((len(q), model.nbody, 4))
    for k, row in enumerate(q):
        data.qpos[: len(loaded.home)] = loaded.home
        data.qpos[address] = row
        mujoco.mj_kinematics(model, data)
        xpos[k], xquat[k] = data.xpos, data.xquat
    return xpos, xquat


def imitator_objects(scene: Scene, demonstrator: str, imitator: str, side: str) -> Scene:
    """``scene`` (the demonstrator's) as ``imitator``'s arm on ``side`` reproduces in it (3.4.3)."""
    arm, other = load_robot(demonstrator).arm(side), load_robot(imitator).arm(side)
    return imitator_scene(scene, arm, other, arm_length_ratio(arm_reach(arm), arm_reach(other)))


class ImitatorBody:
    """The imitator's body in one browser's scene, drawn in place of the demonstrator.

    Parameters
    ----------
    view : studio.ui.view.ClientView
        The browser's view: its ``client`` scene, the session's own robot ``robot_view``, objects
        ``object_nodes`` and hand handle (``show_handle``), hidden while the imitator is shown, and its
        ``session`` (scene, robot, arm).
    """

    def __init__(self, view: StudioView) -> None:
        self.owner, self.target, self.demonstrator = view, view.client, view.robot_view
        self.view: render.RobotView | None = None
        self.robot: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._hand: np.ndarray | None = None
        """The demonstrator's hand when the imitator appeared [m]."""

    @property
    def shown(self) -> bool:
        return self.view is not None

    def on_event(self, event: Event) -> None:
        """Show an imitator's reproduction; bring the demonstrator back on anything the demonstrator does."""
        if event.kind == "reproduction" and event.data.get("imitator"):
            self.show(event.data["imitator"], event.data["joint_names"], event.arrays["joint_angles"],
                      event.arrays.get("t"))  # fmt: skip
        elif event.kind == "reproduction" or event.kind in _DEMONSTRATOR_EVENTS:
            self.hide()

    def show_record(self, record: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> None:
        """A stored reproduction (a reload): an imitator's is shown at its final posture."""
        if record.get("imitator"):
            names = load_robot(record["robot"]).arm(record["arm"]).joint_names
            self.show(record["imitator"], names, arrays["joint_angles"][-1:], None)

    def show(
        self, robot: str, joint_names: Sequence[str], joint_angles: npt.ArrayLike, t: npt.ArrayLike | None
    ) -> None:
        """Draw ``robot`` in place of the demonstrator and play ``joint_angles`` (T, n) over ``t`` (T,) [s]
        in real time, ending at the final posture."""
        xpos, xquat = imitator_poses(robot, joint_names, joint_angles)
        session = self.owner.session
        with session.lock:
            scene, demonstrator, side = session.scene, session.robot, session.arm
            hand = session.world().hand_position()
        try:
            objects: Scene | None = imitator_objects(scene, demonstrator, robot, side)
        except StudioError:  # the scene no longer fits the imitator's table: the demonstrator's is shown
            objects = None
        t = None if t is None else np.asarray(t, dtype=float)
        times = t - t[0] if t is not None and len(t) == len(xpos) else PLAYBACK_STEP * np.arange(len(xpos))
        with self._lock:
            self._stop.set()
            self._stop = stop = threading.Event()
            if self.robot != robot:
                self._remove()
                self.view = render.RobotView(self.target, load_robot(robot).mj_model, root=ROOT)
                self.robot = robot
            view = self.view
            self._hand = hand  # the demonstrator's first move away from here brings it back
            self._set_demonstrator_visible(False, objects is not None)
            if objects is not None:
                overlays.draw_objects(self.target, objects, root=OBJECTS)
            view.update(xpos[0], xquat[0])
        if len(xpos) > 1:
            args = (view, stop, xpos, xquat, times)
            threading.Thread(target=self._play, args=args, name="studio-imitator", daemon=True).start()

    def demonstrator_moved(self, hand: npt.ArrayLike) -> None:
        """The demonstrator's hand is at ``hand`` [m]: once it has moved, the demonstrator comes back."""
        if self.view is None:
            return
        if self._hand is None or np.linalg.norm(np.asarray(hand, dtype=float) - self._hand) > MOVED:
            self.hide()

    def hide(self) -> None:
        """Take the imitator away and show the demonstrator again."""
        with self._lock:
            self._stop.set()
            if self.view is None:
                return
            self._remove()
            self._set_demonstrator_visible(True, True)

    def stop(self) -> None:
        """Stop playing (the view is closing); nothing is drawn any more."""
        self._stop.set()

    def _remove(self) -> None:
        if self.view is not None:
            self.view.remove()
        self.target.scene.remove_by_name(OBJECTS)
        self.view, self.robot = None, None

    def _set_demonstrator_visible(self, visible: bool, objects: bool) -> None:
        """Show or hide the session's robot, its hand's handle (it would float where no robot is drawn)
        and (with ``objects``) its objects."""
        frames = list(self.demonstrator.frames)
        if objects:
            frames += [frame for frame, _ in self.owner.object_nodes.values()]
        for frame in frames:
            frame.visible = visible
        self.owner.show_handle(visible)

    def _play(
        self, view: render.RobotView, stop: threading.Event, xpos: np.ndarray, xquat: np.ndarray,
        times: np.ndarray,
    ) -> None:  # fmt: skip
        start = time.monotonic()
        while not stop.wait(1.0 / FRAME_RATE):
            k = min(int(np.searchsorted(times, time.monotonic() - start, side="right")) - 1, len(xpos) - 1)
            with self._lock:  # not after a hide or a newer show
                if stop.is_set():
                    return
                view.update(xpos[k], xquat[k])
            if k == len(xpos) - 1:
                return
