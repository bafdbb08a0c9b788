"""One Rerun recording per session (``sessions/<id>/recording.rrd``), written by one thread.

Rerun's ``set_time`` is thread-local, so every ``log_*`` call only snapshots its arguments and puts them on a
queue; a single writer thread owns the :class:`rerun.RecordingStream` and does the logging. Recording is best
effort: a bad call or a Rerun error is logged (``logging``), never raised to the caller.

What is drawn, and where (the entity paths), is :mod:`studio.store.record_entities`.

The file gets its footer (and passes ``rerun rrd verify``) when the recorder closes; :meth:`Recorder.snapshot`
gives a complete copy while recording goes on, made apart so that the file itself is not rewritten. A
recorder opened on an existing file (a session loaded again, even after a crash left the file without
footer) carries its content into the new file. No Rerun stream outlives its use
(:mod:`studio.store.record_streams`).
"""

from __future__ import annotations

import contextlib
import copy
import logging
import os
import queue
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun_bindings

from studio.store.record_entities import (
    draw_arm,
    draw_command,
    draw_demonstration,
    draw_gmm,
    draw_gmr,
    draw_reproduction,
    draw_scene,
    draw_trials,
    draw_view_coordinates,
)
from studio.store.record_streams import BLUEPRINTS, LIFECYCLE, release

_log = logging.getLogger(__name__)
_STOP = object()
TRIAL_BATCH = 0.25  # [s] trials are gathered this long, then written as columns (a row costs ~0.3 ms alone)


class _Request:
    """A flush or snapshot asked of the writer thread; ``done`` is set when it is answered."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.done = threading.Event()
        self.result: bytes | None = None


def rerun_disabled_by_env() -> bool:
    """True when the environment variable ``RERUN`` is ``off`` (or ``0``, ``false``, ``no``)."""
    return os.environ.get("RERUN", "").strip().lower() in ("off", "0", "false", "no")


class Recorder:
    """The Rerun recording of one session, written to ``path`` by one writer thread.

    Parameters
    ----------
    path : Path
        The ``.rrd`` file. If it exists (a session loaded again), its content is carried into the new file.
    recording_id : str
        Rerun recording id (the session id), so every part of one session's recording is the same recording.
    enabled : bool, default True
        False (or the environment variable ``RERUN=off``) records nothing: no thread, no file.
    application_id : str, default "rbd-studio"
    """

    def __init__(
        self, path: Path, recording_id: str, *, enabled: bool = True, application_id: str = "rbd-studio"
    ) -> None:
        self.path = Path(path)
        self.enabled = enabled and not rerun_disabled_by_env()
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._closed = False
        self._best: dict[str, float] = {}  # Best reward per job; this and _carried: writer thread only.
        self._carried = False
        self._thread: threading.Thread | None = None
        if self.enabled:
            self._thread = threading.Thread(
                target=self._run,
                args=(recording_id, application_id),
                name=f"rerun-{recording_id}",
                daemon=True,
            )
            self._thread.start()

    # --- public API: every method returns at once --------------------------------------------------------
    def log_command(self, text: str) -> None:
        """A command given by the learner, in the text log."""
        self._put(draw_command, text)

    def log_scene(self, objects: Sequence[dict[str, Any]]) -> None:
        """The objects on the table: dicts with ``name``, ``kind``, ``position`` (3,), ``size`` (3,) [m]."""
        self._put(draw_scene, objects)

    def log_demonstration(
        self, index: int, t: Any, joint_names: Sequence[str], joint_angles: Any, hand_path: Any
    ) -> None:
        """Demonstration ``index``: times (T,) [s], joint angles (T, n) [rad], hand path (T, 3) [m]."""
        self._put(draw_demonstration, index, t, joint_names, joint_angles, hand_path)

    def log_arm(self, owner: str, name: object, motion: dict[str, Any]) -> None:
        """The arm replaying demonstration or reproduction ``name`` (``owner`` "demonstrations" or
        "reproductions"): ``motion`` has ``t``, ``links``, ``translations``, ``quaternions`` and ``segments``
        (:func:`studio.session.replay.arm_motion`'s)."""
        keys = ("t", "links", "translations", "quaternions", "segments")
        self._put(draw_arm, owner, name, *(motion[k] for k in keys))

    def log_gmm(self, frame: str, means: Any, covariances: Any) -> None:
        """The spatial part of a GMM in the world frame: means (K, 3) [m], covariances (K, 3, 3), (3.19)."""
        self._put(draw_gmm, frame, means, covariances)

    def log_gmr(self, frame: str, t: Any, mean: Any, covariance: Any) -> None:
        """GMR of a frame (world): t (T,) [s], mean (T, 3) [m] (3.22), covariance (T, 3, 3) (3.24)."""
        self._put(draw_gmr, frame, t, mean, covariance)

    def log_reproduction(
        self,
        name: str,
        t: Any,
        hand_path: Any,
        joint_angles: Any,
        success: bool,
        cost: float,
        joint_names: Sequence[str] | None = None,
    ) -> None:
        """A reproduction: t (T,) [s], hand path (T, 3) [m], joint angles (T, n) [rad], success, cost H."""
        self._put(draw_reproduction, name, t, hand_path, joint_angles, success, cost, joint_names)

    def log_trial(self, job: str, index: int, reward: float, success: bool, hand_path: Any) -> None:
        """Trial ``index`` of relearning job ``job``: its reward, success, hand path (T, 3) [m] (batched)."""
        if self.enabled and not self._closed:
            row = (str(job), int(index), float(reward), bool(success), np.array(hand_path, float))
            self._queue.put((time.time(), self._trials, row))

    def flush(self, timeout: float = 30.0) -> bool:
        """Wait until everything logged so far is written to the file; False if ``timeout`` [s] ran out."""
        if self._thread is None or not self._thread.is_alive():
            return True
        request = _Request("flush")
        self._queue.put(request)
        return request.done.wait(timeout)

    def snapshot(self, timeout: float = 30.0) -> bytes | None:
        """The bytes of a complete .rrd (footer included) of everything logged so far, for a download.

        The file is closed, read and reopened (carrying its content), so recording goes on. None when
        recording is off or the writer did not answer within ``timeout`` [s].
        """
        if self._thread is None or not self._thread.is_alive():
            return None
        request = _Request("snapshot")
        self._queue.put(request)
        return request.result if request.done.wait(timeout) else None

    def close(self, timeout: float = 30.0) -> None:
        """Write what is queued, close the file and join the writer thread (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join(timeout)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the writer thread --------------------------------------------------------------------------------
    def _put(self, write: Callable[..., None], *args: Any) -> None:
        if not self.enabled or self._closed:
            return
        try:
            snapshot = copy.deepcopy(args)  # The caller may change its arrays once we return.
        except Exception:
            _log.exception("Rerun: cannot record %s", write.__name__)
            return
        self._queue.put((time.time(), write, snapshot))

    def _run(self, recording_id: str, application_id: str) -> None:
        rec = self._open(recording_id, application_id)
        pending = None  # an item taken from the queue after a run of trials
        while (item := self._queue.get() if pending is None else pending) is not _STOP:
            pending = None
            if isinstance(item, _Request):
                if item.kind == "snapshot" and rec is not None and self._flush(rec):
                    item.result = self._copy(recording_id, application_id)
                elif rec is not None:
                    self._flush(rec)
                item.done.set()
                continue
            wall_clock, write, args = item
            if write == self._trials:  # with the trials queued behind it, written together
                args, pending = self._queued_trials([(wall_clock, args)])
            if rec is None:
                continue
            try:
                rec.reset_time()
                rec.set_time("wall_clock", timestamp=wall_clock)
                write(rec, *args)
            except Exception:
                _log.exception("Rerun: %s failed", write.__name__)
        if rec is not None:
            with LIFECYCLE:  # the stream's end and the sweep that frees it, one process-wide at a time
                self._finish(rec)
                rec = None
                release()

    def _open(self, recording_id: str, application_id: str) -> rr.RecordingStream | None:
        """Start the file; the content of an earlier file of this session is moved aside and carried in.

        The earlier file is dropped once the new one is flushed with it: an earlier file still aside means a
        carry was cut off (a crash), so the file beside it holds only a part of it and is dropped instead.
        """
        previous = self.path.with_name(f"{self.path.stem}.previous.rrd")
        with LIFECYCLE:
            return self._start(previous, recording_id, application_id)

    def _start(self, previous: Path, recording_id: str, application_id: str) -> rr.RecordingStream | None:
        try:
            if previous.is_file():
                self.path.unlink(missing_ok=True)
            elif self.path.is_file() and self.path.stat().st_size > 0:
                os.replace(self.path, previous)
            rec = rr.RecordingStream(application_id, recording_id=recording_id)
            rerun_bindings.save(  # the earlier file brings its blueprint: one blueprint per file
                path=str(self.path),
                default_blueprint=None if previous.is_file() else BLUEPRINTS.storage(application_id),
                recording=rec.to_native(),
                write_footer=True,
            )
            if previous.is_file():
                rec.log_file_from_path(previous)
            draw_view_coordinates(rec)
            if previous.is_file() and self._flush(rec):  # the flush waits for the carry
                previous.unlink()
            self._carried = True
            return rec
        except Exception:
            _log.exception("Rerun: cannot open %s; this session is not recorded", self.path)
            self._carried = False  # Keep the earlier file: its content is not in the new one.
            return None

    def _copy(self, recording_id: str, application_id: str) -> bytes | None:
        """A complete .rrd (footer included) of the flushed file, made by a stream of its own that is freed
        after: the file being written is left as it is."""
        with LIFECYCLE:
            return self._copied(recording_id, application_id)

    def _copied(self, recording_id: str, application_id: str) -> bytes | None:
        copy = self.path.with_name(f".tmp-{self.path.stem}-download.rrd")  # a crash leaves a leftover
        stream: rr.RecordingStream | None = None
        try:
            stream = rr.RecordingStream(application_id, recording_id=recording_id)
            rerun_bindings.save(path=str(copy), default_blueprint=None, recording=stream.to_native())
            stream.log_file_from_path(self.path)
            stream.flush(timeout_sec=30.0)
            stream.disconnect()
            return copy.read_bytes()
        except Exception:
            _log.exception("Rerun: cannot copy %s", self.path)
            return None
        finally:
            stream = None
            release()
            copy.unlink(missing_ok=True)

    def _finish(self, rec: rr.RecordingStream) -> bool:
        """Flush and close the file (writing its footer); drop the earlier file once carried."""
        if not self._flush(rec):
            return False
        rec.disconnect()
        if self._carried:
            self.path.with_name(f"{self.path.stem}.previous.rrd").unlink(missing_ok=True)
        return True

    @staticmethod
    def _flush(rec: rr.RecordingStream) -> bool:
        try:
            rec.flush(timeout_sec=30.0)
            return True
        except Exception:
            _log.exception("Rerun: flush failed")
            return False

    def _queued_trials(self, trials: list[tuple[float, tuple]]) -> tuple[tuple, Any]:
        """``(trials,)`` with those (wall clock, row) queued in the next TRIAL_BATCH s; the next item."""
        end = time.monotonic() + TRIAL_BATCH
        with contextlib.suppress(queue.Empty):
            while (left := end - time.monotonic()) > 0:
                item = self._queue.get(timeout=left)
                if not (isinstance(item, tuple) and item[1] == self._trials):
                    return (trials,), item
                trials.append((item[0], item[2]))
        return (trials,), None

    def _trials(self, rec: rr.RecordingStream, trials: list[tuple[float, tuple]]) -> None:
        """Write trials (wall clock, row), those of each job as one batch of columns."""
        jobs: dict[str, list[tuple]] = {}
        for wall_clock, (job, index, reward, success, path) in trials:
            self._best[job] = max(self._best.get(job, -np.inf), reward)
            jobs.setdefault(job, []).append((wall_clock, index, reward, self._best[job], success, path))
        for job, rows in jobs.items():
            draw_trials(rec, job, *map(list, zip(*rows, strict=True)))
