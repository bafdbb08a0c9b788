"""Demonstrations: by the scripted teacher, uploaded, or kinesthetic (start, drag
targets, stop); listed and deleted.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from studio.demos.demonstration import MIN_SAMPLES, Demonstration
from studio.exceptions import Conflict, InvalidInput, NotFound
from studio.session.checks import check_integer
from studio.session.data import (
    demonstration_from_upload,
    describe_demonstration,
    new_start,
)
from studio.session.files import (
    save_demonstration,
)
from studio.session.state import DRAG_STEP, TASKS, SessionState
from studio.session.teaching import owners_of, training_keys
from studio.session.verdicts import check_demonstration
from studio.sim.robot import load_robot
from studio.sim.world import RECORD_EVERY, TIMESTEP
from studio.tasks.lessons import get_lesson

MAX_DELETED = 20
"""Deleted demonstrations kept for an undo (the oldest files are removed beyond)."""

SAMPLE_PERIOD = RECORD_EVERY * TIMESTEP
"""Time between two samples of a kinesthetic recording [s] (100 Hz)."""


class DemonstrationCommands(SessionState):
    """The session's demonstrating commands."""

    def _add_demonstration(self, demo: Demonstration, keep: bool | None = None) -> dict[str, Any]:
        k = self._next_demo
        save_demonstration(self.store, self.id, k, demo)
        self._next_demo = k + 1
        self.demonstrations[k] = demo
        self.checks[k] = {**check_demonstration(demo, self.task, self.scene), "keep": keep}
        self._save()
        view = self._view(k, arrays=False)
        self._emit(
            "demonstration_recorded",
            {
                key: view[key]
                for key in ("index", "samples", "duration", "source", "joint_names", "robot", "check", "used")
            },
            {"t": demo.t, "joint_angles": demo.joint_angles, "hand_path": demo.hand_path},
        )
        return view

    def _view(self, k: int, arrays: bool) -> dict[str, Any]:
        """Demonstration ``k`` with its check and whether the next training uses it."""
        _, keys = training_keys(owners_of(self.demonstrations), self.checks, self.robot, self.arm)
        view = describe_demonstration(k, self.demonstrations[k], arrays=arrays)
        return {**view, "check": self.checks.get(k), "used": k in keys}

    def auto_demonstrate(self, count: int = 4, seed: int = 1) -> list[dict[str, Any]]:
        """Record ``count`` demonstrations of the session's task by its scripted teacher through a sim arm.

        The teacher works on its own world (the task's table, varied object positions and starts, as in the
        thesis), so the learner's obstacles never get in its way.
        """
        with self._lock:
            self._idle("auto-demonstrating")
            if self.task is None:
                raise Conflict(f"auto-demonstrate: choose a task first (one of {list(TASKS)})")
            check_integer(count, "count", 1, 100)
            check_integer(seed, "seed", 0)
            demos = get_lesson(self.task).demonstrate(self.robot, self.arm, count, seed, self.variant)
            return [self._add_demonstration(d) for d in demos]

    def upload_demonstration(self, payload: Mapping[str, Any]) -> dict[str, Any]:
        """Add a demonstration given as arrays (see :func:`demonstration_from_upload`); ``payload["keep"]``
        (true, false or absent) is as :meth:`keep_demonstration`'s."""
        with self._lock:
            keep = payload.get("keep")
            if keep is not None and not isinstance(keep, bool):
                raise InvalidInput(f"keep: {keep!r}, expected true, false or null", field="keep")
            arm = load_robot(self.robot).arm(self.arm)
            demo = demonstration_from_upload(payload, arm, self.scene, self.robot)
            return self._add_demonstration(demo, keep)

    def import_demonstration(self, demo: Demonstration, keep: bool | None = None) -> dict[str, Any]:
        """Add a whole demonstration as read from its files (CSV, or ``studio teach``'s npz + json), every
        array and its meta kept; it must be of the session's robot and arm."""
        with self._lock:
            joints = load_robot(self.robot).arm(self.arm).joint_names
            if (demo.robot, demo.arm, tuple(demo.joint_names)) != (self.robot, self.arm, tuple(joints)):
                raise InvalidInput(
                    f"robot: a demonstration of {demo.robot} {demo.arm} ({list(demo.joint_names)}) cannot "
                    f"join a session of {self.robot} {self.arm} ({list(joints)})",
                    field="robot",
                )
            return self._add_demonstration(demo, keep)

    def start_recording(self) -> dict[str, Any]:
        """Start a kinesthetic demonstration: the arm samples at 100 Hz while drag targets move its hand."""
        with self._lock:
            if self._recording:
                raise Conflict("recording: a demonstration is already being recorded; stop it first")
            world = self.world()
            world.start_recording()
            self._recording, self._recording_since = True, world.time
            self._emit("recording_started", {})
            return self.recording_state()

    def set_target(self, position: Sequence[float], dt: float = DRAG_STEP) -> dict[str, Any]:
        """Move the drag target to ``position`` (3,) [m] and advance the simulation by ``dt`` [s]."""
        with self._lock:
            if not isinstance(dt, int | float) or not 0.002 <= dt <= 1.0:
                raise InvalidInput(f"dt: {dt!r}, expected a number in [0.002, 1.0] s", field="dt")
            world = self.world()
            world.set_target(position)
            world.step(float(dt))
            return self.recording_state()

    def new_start(self, seed: int = 0) -> dict[str, Any]:
        """Put the arm at a new start posture near rest (seeded, like the scripted teacher's starts), so
        the next demonstration begins somewhere else without recording the move there."""
        with self._lock:
            self._idle("moving the arm to a new start")
            check_integer(seed, "seed", 0)
            new_start(self.world(), seed)
            return self.recording_state()

    def recording_state(self) -> dict[str, Any]:
        """Whether a demonstration is being recorded, the hand position and the joint angles."""
        with self._lock:
            world = self.world()
            return {
                "recording": self._recording,
                "elapsed": world.time - self._recording_since if self._recording else 0.0,
                "hand": world.hand_position().tolist(),
                "joint_angles": world.joint_positions().tolist(),
            }

    def stop_recording(self) -> dict[str, Any]:
        """End the kinesthetic demonstration and store it (on disk before this returns)."""
        with self._lock:
            if not self._recording:
                raise Conflict("recording: no demonstration is being recorded; start one first")
            elapsed, shortest = self.world().time - self._recording_since, (MIN_SAMPLES - 0.5) * SAMPLE_PERIOD
            if elapsed < shortest:  # refused before the world stops sampling: the recording goes on
                raise InvalidInput(
                    f"recording: {elapsed:.3f} s recorded, at least {shortest:.3f} s ({MIN_SAMPLES} samples) "
                    "needed; move the hand on and stop again",
                    field="recording",
                )
            self._recording = False
            demo = self.world().stop_recording(meta={"source": "kinesthetic"})
            return self._add_demonstration(demo)

    def list_demonstrations(self) -> list[dict[str, Any]]:
        """Every demonstration (hand paths only)."""
        with self._lock:
            return [self._view(k, arrays=False) for k in sorted(self.demonstrations)]

    def demonstration(self, k: int) -> dict[str, Any]:
        """Demonstration ``k`` with every array."""
        with self._lock:
            if k not in self.demonstrations:
                raise NotFound(f"demonstration {k} not found; demonstrations: {sorted(self.demonstrations)}")
            return self._view(k, arrays=True)

    def keep_demonstration(self, k: int, keep: bool | None) -> dict[str, Any]:
        """Whether demonstration ``k`` trains the model whatever its check says (None: as the check says:
        a demonstration that missed the goal is left out)."""
        with self._lock:
            if keep is not None and not isinstance(keep, bool):
                raise InvalidInput(f"keep: {keep!r}, expected true, false or null", field="keep")
            self.demonstration(k)
            check = self.checks.get(k) or check_demonstration(self.demonstrations[k], self.task, self.scene)
            self.checks[k] = {**check, "keep": keep}
            self._save()
            view = self._view(k, arrays=False)
            self._emit("demonstration_kept", {"index": k, "keep": keep, "used": view["used"]})
            return view

    def delete_demonstration(self, k: int) -> None:
        """Remove demonstration ``k`` (the model stays until the next training); its file stays, so
        :meth:`restore_demonstration` can undo this for the last :data:`MAX_DELETED` deletions."""
        with self._lock:
            self.demonstration(k)
            self.deleted[k] = self.demonstrations.pop(k)
            forgotten = sorted(self.deleted)[:-MAX_DELETED]
            for old in forgotten:  # only the last MAX_DELETED deletions can be undone
                del self.deleted[old]
                self.checks.pop(old, None)
            self._save()
            for old in forgotten:
                self.store.delete_file(self.id, f"demonstrations/{old}.npz")
            self._emit("demonstration_deleted", {"index": k})

    def restore_demonstration(self, k: int) -> dict[str, Any]:
        """Undo the deletion of demonstration ``k``: it is back in the list with its index and check."""
        with self._lock:
            if k not in self.deleted:
                raise NotFound(f"demonstration {k} was not deleted; deleted: {sorted(self.deleted)}")
            self.demonstrations[k] = self.deleted.pop(k)
            self._save()
            view = self._view(k, arrays=False)
            demo = self.demonstrations[k]
            self._emit(  # its own event: nothing moved, the arm stands where it stood
                "demonstration_restored",
                {key: view[key] for key in ("index", "samples", "duration", "source", "joint_names")},
                {"t": demo.t, "joint_angles": demo.joint_angles, "hand_path": demo.hand_path},
            )
            return view

    # --- commands: learning ------------------------------------------------------------------------------
