"""Practice that is kept: a successful relearning job plays the "ds" reproduction of its situation.

When a relearning job starts, the session notes its situation (``practice``: the job, the scene, the start
and the training it improves). Once the job has ended with a successful best trial, Try it with "ds" from
that start in that scene plays the best trial's parameters (the speed profile's output means, 4.3)
instead of the taught ones, until the scene, the start or the training changes, or the learner forgets the
practice. :func:`practice_view` says which model plays, in words.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from studio.exceptions import ModelError
from studio.session.jobs import SessionJobs
from studio.sim.scene import Scene
from studio.store.folder import Store

TRIAL_PATHS = 8
"""Hand paths of a job's last trials kept for the studio to redraw (with the best one)."""
PRACTISED_METHOD = "ds"
"""The reproduction method relearning improves: the DS modulated by the learned speed profile (4.3-4.8)."""
TAUGHT = "taught"


def situation(scene: Scene, start: np.ndarray | None, model_info: Mapping[str, Any] | None) -> dict:
    """The situation a practice holds for: the scene's objects, the start posture and the training."""
    return {
        "scene": scene.to_dict(),
        "start": None if start is None else np.asarray(start, float).tolist(),
        "trained": None if model_info is None else model_info.get("trained"),
    }


def same_scene(a: Any, b: Any) -> bool:
    """Whether two ``Scene.to_dict()`` hold the same objects at the same places (within 1 um)."""
    objects_a, objects_b = Scene.from_dict(a), Scene.from_dict(b)
    if [(o.name, o.kind) for o in objects_a] != [(o.name, o.kind) for o in objects_b]:
        return False
    return all(
        np.allclose(p.position, q.position, atol=1e-6) and np.allclose(p.size, q.size, atol=1e-6)
        for p, q in zip(objects_a, objects_b, strict=True)
    )


def holds(practice: Mapping[str, Any], now: Mapping[str, Any]) -> bool:
    """Whether ``practice`` was made in the situation ``now`` (:func:`situation`)."""
    if practice.get("trained") != now["trained"] or not same_scene(practice["scene"], now["scene"]):
        return False
    a, b = practice.get("start"), now["start"]
    return (a is None and b is None) or (a is not None and b is not None and np.allclose(a, b, atol=1e-6))


def job_state(jobs: SessionJobs, job_id: str) -> dict[str, Any] | None:
    """The full state of job ``job_id`` (with its best parameters), or None if it is unknown."""
    if job_id in jobs.running:
        return jobs.running[job_id].snapshot()
    return jobs.past.get(job_id)


StateOf = Callable[[str], Mapping[str, Any] | None]
"""``state_of(job_id)``: a job's full state (with its best parameters), None if unknown."""


def best_parameters(practice: Mapping[str, Any] | None, state_of: StateOf) -> np.ndarray | None:
    """The parameters of the practice's best trial once its job has ended with success, else None."""
    if practice is None:
        return None
    state = state_of(practice["job"])
    if state is None or state.get("status") == "running" or not state.get("success"):
        return None
    params = state.get("best_params")
    return None if params is None else np.asarray(params, float)


def playing(practice: Mapping[str, Any] | None, state_of: StateOf, now: Mapping[str, Any]) -> str:
    """Which model the "ds" reproduction plays in situation ``now``: "practised: <method>, job <id>" or
    "taught"."""
    if practice is None or best_parameters(practice, state_of) is None or not holds(practice, now):
        return TAUGHT
    return f"practised: {practice['method']}, job {practice['job']}"


def practice_view(
    practice: Mapping[str, Any] | None,
    state_of: StateOf,
    scene: Mapping[str, Any],
    model_info: Mapping[str, Any] | None,
) -> dict[str, Any] | None:
    """The practice for the summary: its job, method, start, whether it succeeded and what plays "ds" from
    its start in ``scene`` (``Scene.to_dict()``) now (None without a practice)."""
    if practice is None:
        return None
    state = state_of(practice["job"]) or {}
    now = {"scene": scene, "start": practice.get("start"), "trained": (model_info or {}).get("trained")}
    plays = playing(practice, state_of, now)
    return {
        "job": practice["job"],
        "method": practice["method"],
        "start": practice.get("start"),
        "status": state.get("status"),
        "success": bool(state.get("success")),
        "best_trial": state.get("best_trial"),
        "reproduction_method": PRACTISED_METHOD,
        "applies": plays != TAUGHT,
        "playing": plays,
    }


def comparison(reproductions: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """The last reproduction of each method on the demonstrator (what Compare showed): id, success, H,
    the distance to the goal and which model played."""
    out: dict[str, dict[str, Any]] = {}
    for view in reproductions:
        if view.get("imitator") is None:
            out[view["method"]] = {
                key: view.get(key) for key in ("id", "success", "H", "reached_distance", "played")
            }
    return out


@dataclass(frozen=True, eq=False)
class PractisedReproduction:
    """The best trial of a practice replayed: what :func:`studio.session.data.reproduction_record` reads."""

    method: str
    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    success: bool
    reason: str
    H: float
    H_per_frame: dict[str, float] = field(default_factory=dict)
    gamma: float | None = None


def replay(problem: Any, params: np.ndarray | None) -> PractisedReproduction:
    """Roll ``problem`` (a :class:`~studio.arm.rollout.ArmReachingProblem`) out with ``params`` once,
    noise-free, as a reproduction."""
    if params is None:
        raise ModelError("reproduce: the practice has no successful best trial to play")
    rollout = problem.rollout(np.asarray(params, float), np.random.default_rng(0))
    joints = (rollout.info or {}).get("joint_angles")
    setup = getattr(problem, "setup", None)
    if joints is None or setup is None:
        raise ModelError("reproduce: this relearning problem cannot be replayed on the arm")
    hand = np.asarray(rollout.trajectory, float)
    t = np.arange(len(hand)) * float(setup.model.dt)
    reason = str(rollout.info.get("reason", ""))
    return PractisedReproduction(
        PRACTISED_METHOD,
        t,
        np.asarray(joints, float),
        hand,
        bool(rollout.success),
        reason,
        abs(rollout.reward),
    )


def trial_paths_file(job_id: str) -> str:
    """Where a job's last trials' hand paths are kept: ``runs/<job>-paths.npz``."""
    return f"runs/{job_id}-paths.npz"


class TrialPaths:
    """The hand paths of a job's last :data:`TRIAL_PATHS` trials, gathered from its events and written to
    :func:`trial_paths_file` when it ends; ``emit`` wraps the job's event callback."""

    def __init__(self, store: Store, session_id: str, forward: Callable[[str, dict, Mapping], None]) -> None:
        self.store, self.session_id, self._forward = store, session_id, forward
        self._recent: deque[tuple[int, np.ndarray]] = deque(maxlen=TRIAL_PATHS)
        self._lock = threading.Lock()  # the job's worker appends while a command reads

    def emit(self, kind: str, data: dict[str, Any], arrays: Mapping[str, np.ndarray]) -> None:
        """Keep a trial's path, write the kept ones when the job ends, then pass the event on."""
        if kind == "trial" and "hand_path" in arrays:
            with self._lock:
                self._recent.append((int(data["index"]), np.asarray(arrays["hand_path"], float)))
        elif kind == "job_done":
            recent = self._kept()
            self.store.save_array_bundle(
                self.session_id,
                trial_paths_file(str(data["id"])),
                {f"trial_{i}": path for i, path in recent},
                {"indices": [i for i, _ in recent]},
            )
        self._forward(kind, data, arrays)

    def _kept(self) -> list[tuple[int, np.ndarray]]:
        with self._lock:
            return list(self._recent)

    def views(self) -> list[dict[str, Any]]:
        """``[{"index", "hand_path"}]`` of the kept trials, oldest first."""
        return [{"index": i, "hand_path": path.tolist()} for i, path in self._kept()]


def stored_trial_paths(store: Store, session_id: str, job_id: str) -> list[dict[str, Any]]:
    """The trial paths a finished job left in :func:`trial_paths_file` (empty if it left none)."""
    if not store.path_of(session_id, trial_paths_file(job_id)).is_file():
        return []
    arrays, meta = store.load_array_bundle(session_id, trial_paths_file(job_id))
    return [{"index": int(i), "hand_path": arrays[f"trial_{i}"].tolist()} for i in meta["indices"]]
