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
from studio.sim.robot import load_robot
from studio.sim.world import RECORD_EVERY, TIMESTEP
from studio.tasks import get_task

SAMPLE_PERIOD = RECORD_EVERY * TIMESTEP
"""Time between two samples of a kinesthetic recording [s] (100 Hz)."""


class DemonstrationCommands(SessionState):
    """The session's demonstrating commands."""

    def _add_demonstration(self, demo: Demonstration) -> dict[str, Any]:
        k = self._next_demo
        save_demonstration(self.store, self.id, k, demo)
        self._next_demo = k + 1
        self.demonstrations[k] = demo
        self._save()
        view = describe_demonstration(k, demo, arrays=False)
        self._emit(
            "demonstration_recorded",
            {key: view[key] for key in ("index", "samples", "duration", "source", "joint_names")},
            {"t": demo.t, "joint_angles": demo.joint_angles, "hand_path": demo.hand_path},
        )
        return view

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
            demos = get_task(self.task).demonstrate(self.robot, self.arm, count, seed)
            return [self._add_demonstration(d) for d in demos]

    def upload_demonstration(self, payload: Mapping[str, Any]) -> dict[str, Any]:
        """Add a demonstration given as arrays (see :func:`demonstration_from_upload`)."""
        with self._lock:
            arm = load_robot(self.robot).arm(self.arm)
            return self._add_demonstration(demonstration_from_upload(payload, arm, self.scene, self.robot))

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
            return [
                describe_demonstration(k, d, arrays=False) for k, d in sorted(self.demonstrations.items())
            ]

    def demonstration(self, k: int) -> dict[str, Any]:
        """Demonstration ``k`` with every array."""
        with self._lock:
            if k not in self.demonstrations:
                raise NotFound(f"demonstration {k} not found; demonstrations: {sorted(self.demonstrations)}")
            return describe_demonstration(k, self.demonstrations[k], arrays=True)

    def delete_demonstration(self, k: int) -> None:
        """Remove demonstration ``k`` (the model stays until the next training)."""
        with self._lock:
            self.demonstration(k)
            del self.demonstrations[k]
            self._save()
            self.store.delete_file(self.id, f"demonstrations/{k}.npz")
            self._emit("demonstration_deleted", {"index": k})

    # --- commands: learning ------------------------------------------------------------------------------
