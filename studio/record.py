"""One Rerun recording per session (``sessions/<id>/recording.rrd``), written by one thread.

Rerun's ``set_time`` is thread-local, so every ``log_*`` call only snapshots its arguments and puts them on a
queue; a single writer thread owns the :class:`rerun.RecordingStream` and does the logging. Recording is best
effort: a bad call or a Rerun error is logged (``logging``), never raised to the caller.

Entities (``rerun rrd print -v`` lists them)::

    log/commands                          text log of the learner's commands
    log/results                           text log of reproductions and trials
    world/scene/<object>                  boxes of the scene objects (cleared and redrawn on each change)
    world/demonstrations/<k>/hand_path    3-D hand path; .../hand moves along it on the demo_time timeline
    curves/demonstrations/<k>/joint_angles  joint angles over demo_time [rad]
    world/gmm/<frame>                     the GMM's Gaussians as 1-sigma ellipsoids (3.19)
    world/gmr/<frame>/mean, /envelope     GMR mean (3.22), 1-sigma covariance ellipsoids along it (3.24)
    curves/gmr/<frame>/mean, /std         the same over demo_time
    world/reproductions/<name>/hand_path  each reproduction; curves/reproductions/<name>/joint_angles
    world/relearning/<job>/trial          each trial's hand path on the "trial" timeline
    curves/relearning/<job>/reward, /best_reward   the reward curve over trials

Timelines: ``trial`` (sequence), ``demo_time`` (duration, seconds from the demonstration's start) and
``wall_clock`` (timestamp of the call).

The file gets its footer (and passes ``rerun rrd verify``) when the recorder closes; :meth:`Recorder.snapshot`
gives a complete copy while recording goes on. A recorder opened on an existing file (a session loaded again,
even after a crash left the file without footer) carries its content into the new file.
"""

from __future__ import annotations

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
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

_log = logging.getLogger(__name__)
_STOP = object()
_KIND_COLORS = {
    "box": (200, 140, 60),
    "obstacle": (200, 60, 60),
    "dot": (60, 160, 220),
    "forbidden": (150, 60, 200),
}
_PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]
_SUCCESS_COLORS = {True: (40, 180, 80), False: (220, 50, 50)}


class _Request:
    """A flush or snapshot asked of the writer thread; ``done`` is set when it is answered."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.done = threading.Event()
        self.result: bytes | None = None


def rerun_disabled_by_env() -> bool:
    """True when the environment variable ``RERUN`` is ``off`` (or ``0``, ``false``, ``no``)."""
    return os.environ.get("RERUN", "").strip().lower() in ("off", "0", "false", "no")


def default_blueprint() -> rrb.Blueprint:
    """The 3-D scene beside the curves (reward, joint angles, GMR, reproductions) and the text log."""
    curves = rrb.Tabs(
        rrb.TimeSeriesView(origin="/curves/relearning", name="Reward per trial"),
        rrb.TimeSeriesView(origin="/curves/demonstrations", name="Demonstrations"),
        rrb.TimeSeriesView(origin="/curves/gmr", name="GMR"),
        rrb.TimeSeriesView(origin="/curves/reproductions", name="Reproductions"),
    )
    side = rrb.Vertical(curves, rrb.TextLogView(origin="/log", name="Commands"), row_shares=[3, 1])
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="Scene"), side, column_shares=[3, 2])
    )


def _part(name: object) -> str:
    return rr.escape_entity_path_part(str(name))


def _ellipsoids(
    centers: np.ndarray, covariances: np.ndarray, color: tuple[int, ...], label: str | None = None
) -> rr.Ellipsoids3D:
    """1-sigma ellipsoids of Gaussians: axes along the eigenvectors, half sizes sqrt(eigenvalues)."""
    eigenvalues, eigenvectors = np.linalg.eigh(0.5 * (covariances + np.swapaxes(covariances, -1, -2)))
    eigenvectors[np.linalg.det(eigenvectors) < 0, :, 0] *= -1.0  # Proper rotations only.
    return rr.Ellipsoids3D(
        centers=centers,
        half_sizes=np.sqrt(np.clip(eigenvalues, 0.0, None)),
        quaternions=Rotation.from_matrix(eigenvectors).as_quat(),  # xyzw, as Rerun wants.
        colors=[(*color, 90)],
        fill_mode="majorwireframe",
        labels=None if label is None else [label],
    )


def _over_demo_time(rec: rr.RecordingStream, entity: str, t: np.ndarray, values: np.ndarray) -> None:
    rec.send_columns(
        entity, indexes=[rr.TimeColumn("demo_time", duration=t)], columns=rr.Scalars.columns(scalars=values)
    )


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
        self._put(self._command, text)

    def log_scene(self, objects: Sequence[dict[str, Any]]) -> None:
        """The objects on the table: dicts with ``name``, ``kind``, ``position`` (3,), ``size`` (3,) [m]."""
        self._put(self._scene, objects)

    def log_demonstration(
        self, index: int, t: Any, joint_names: Sequence[str], joint_angles: Any, hand_path: Any
    ) -> None:
        """Demonstration ``index``: times (T,) [s], joint angles (T, n) [rad], hand path (T, 3) [m]."""
        self._put(self._demonstration, index, t, joint_names, joint_angles, hand_path)

    def log_gmm(self, frame: str, means: Any, covariances: Any) -> None:
        """The spatial part of a GMM in the world frame: means (K, 3) [m], covariances (K, 3, 3), (3.19)."""
        self._put(self._gmm, frame, means, covariances)

    def log_gmr(self, frame: str, t: Any, mean: Any, covariance: Any) -> None:
        """GMR of a frame (world): t (T,) [s], mean (T, 3) [m] (3.22), covariance (T, 3, 3) (3.24)."""
        self._put(self._gmr, frame, t, mean, covariance)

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
        self._put(self._reproduction, name, t, hand_path, joint_angles, success, cost, joint_names)

    def log_trial(self, job: str, index: int, reward: float, success: bool, hand_path: Any) -> None:
        """Trial ``index`` of relearning job ``job``: its reward, success and hand path (T, 3) [m]."""
        self._put(self._trial, job, index, reward, success, hand_path)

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
        while (item := self._queue.get()) is not _STOP:
            if isinstance(item, _Request):
                if item.kind == "snapshot" and rec is not None and self._finish(rec):
                    item.result = self.path.read_bytes()
                    rec = self._open(recording_id, application_id)
                elif rec is not None:
                    self._flush(rec)
                item.done.set()
                continue
            wall_clock, write, args = item
            if rec is None:
                continue
            try:
                rec.reset_time()
                rec.set_time("wall_clock", timestamp=wall_clock)
                write(rec, *args)
            except Exception:
                _log.exception("Rerun: %s failed", write.__name__)
        if rec is not None:
            self._finish(rec)

    def _open(self, recording_id: str, application_id: str) -> rr.RecordingStream | None:
        """Start the file; the content of an earlier file of this session is moved aside and carried in."""
        previous = self.path.with_name(f"{self.path.stem}.previous.rrd")
        try:
            if self.path.is_file() and self.path.stat().st_size > 0:
                os.replace(self.path, previous)
            rec = rr.RecordingStream(application_id, recording_id=recording_id)
            rec.save(self.path, default_blueprint=default_blueprint())
            if previous.is_file():
                rec.log_file_from_path(previous)
            self._carried = True
            return rec
        except Exception:
            _log.exception("Rerun: cannot open %s; this session is not recorded", self.path)
            self._carried = False  # Keep the earlier file: its content is not in the new one.
            return None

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

    @staticmethod
    def _command(rec: rr.RecordingStream, text: str) -> None:
        rec.log("log/commands", rr.TextLog(str(text), level=rr.TextLogLevel.INFO))

    @staticmethod
    def _scene(rec: rr.RecordingStream, objects: Sequence[dict[str, Any]]) -> None:
        rec.log("world/scene", rr.Clear(recursive=True))
        for obj in objects:
            kind = str(obj.get("kind", "box"))
            rec.log(
                f"world/scene/{_part(obj['name'])}",
                rr.Boxes3D(
                    centers=[np.asarray(obj["position"], float)],
                    half_sizes=[np.asarray(obj["size"], float) / 2.0],
                    labels=[f"{obj['name']} ({kind})"],
                    colors=[_KIND_COLORS.get(kind, (128, 128, 128))],
                    fill_mode="majorwireframe" if kind == "forbidden" else "solid",
                ),
            )

    @staticmethod
    def _demonstration(
        rec: rr.RecordingStream,
        index: int,
        t: Any,
        joint_names: Sequence[str],
        joint_angles: Any,
        hand_path: Any,
    ) -> None:
        t, q, x = (np.asarray(a, float) for a in (t, joint_angles, hand_path))
        color = _PALETTE[int(index) % len(_PALETTE)]
        base = f"world/demonstrations/{_part(index)}"
        rec.log(f"{base}/hand_path", rr.LineStrips3D([x], colors=[color], labels=[f"demonstration {index}"]))
        rec.send_columns(
            f"{base}/hand",
            indexes=[rr.TimeColumn("demo_time", duration=t)],
            columns=rr.Points3D.columns(positions=x),
        )
        curve = f"curves/demonstrations/{_part(index)}/joint_angles"
        rec.log(curve, rr.SeriesLines(names=[str(n) for n in joint_names]), static=True)
        _over_demo_time(rec, curve, t, q.reshape(len(t), -1))

    @staticmethod
    def _gmm(rec: rr.RecordingStream, frame: str, means: Any, covariances: Any) -> None:
        means, covariances = np.asarray(means, float), np.asarray(covariances, float)
        rec.log(f"world/gmm/{_part(frame)}", _ellipsoids(means, covariances, (90, 110, 230), f"GMM {frame}"))

    @staticmethod
    def _gmr(rec: rr.RecordingStream, frame: str, t: Any, mean: Any, covariance: Any) -> None:
        t, mean, covariance = (np.asarray(a, float) for a in (t, mean, covariance))
        base = f"gmr/{_part(frame)}"
        rec.log(f"world/{base}/mean", rr.LineStrips3D([mean], colors=[(20, 20, 20)], labels=[f"GMR {frame}"]))
        every = np.unique(np.linspace(0, len(t) - 1, min(len(t), 25)).astype(int))
        rec.log(f"world/{base}/envelope", _ellipsoids(mean[every], covariance[every], (120, 120, 120)))
        rec.log(f"curves/{base}/mean", rr.SeriesLines(names=["x", "y", "z"]), static=True)
        rec.log(f"curves/{base}/std", rr.SeriesLines(names=["x", "y", "z"]), static=True)
        _over_demo_time(rec, f"curves/{base}/mean", t, mean)
        _over_demo_time(
            rec, f"curves/{base}/std", t, np.sqrt(np.clip(np.diagonal(covariance, 0, 1, 2), 0, None))
        )

    @staticmethod
    def _reproduction(
        rec: rr.RecordingStream,
        name: str,
        t: Any,
        hand_path: Any,
        joint_angles: Any,
        success: bool,
        cost: float,
        joint_names: Sequence[str] | None,
    ) -> None:
        t, x, q = (np.asarray(a, float) for a in (t, hand_path, joint_angles))
        q = q.reshape(len(t), -1)
        outcome = "success" if success else "failure"
        label = f"{name}: {outcome}, H = {float(cost):.4g}"
        rec.log(
            f"world/reproductions/{_part(name)}/hand_path",
            rr.LineStrips3D([x], colors=[_SUCCESS_COLORS[bool(success)]], labels=[label]),
        )
        curve = f"curves/reproductions/{_part(name)}/joint_angles"
        names = (
            [str(n) for n in joint_names] if joint_names is not None else [f"q{j}" for j in range(q.shape[1])]
        )
        rec.log(curve, rr.SeriesLines(names=names), static=True)
        _over_demo_time(rec, curve, t, q)
        rec.log("log/results", rr.TextLog(f"reproduction {label}", level=rr.TextLogLevel.INFO))

    def _trial(
        self, rec: rr.RecordingStream, job: str, index: int, reward: float, success: bool, hand_path: Any
    ) -> None:
        reward = float(reward)
        best = max(self._best.get(job, -np.inf), reward)
        self._best[job] = best
        rec.set_time("trial", sequence=int(index))
        rec.log(
            f"world/relearning/{_part(job)}/trial",
            rr.LineStrips3D([np.asarray(hand_path, float)], colors=[_SUCCESS_COLORS[bool(success)]]),
        )
        rec.log(f"curves/relearning/{_part(job)}/reward", rr.Scalars(reward))
        rec.log(f"curves/relearning/{_part(job)}/best_reward", rr.Scalars(best))
        outcome = "success" if success else "failure"
        rec.log("log/results", rr.TextLog(f"job {job} trial {index}: reward {reward:.4g}, {outcome}"))
