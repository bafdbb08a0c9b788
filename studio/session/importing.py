"""What an imported archive must hold to become a session, and its Rerun recording, rebuilt from its files.

An archive is refused (422, nothing kept) unless its ``session.json`` passes
:func:`~studio.session.records.check_session_record`, every job file passes
:func:`~studio.session.records.check_job_record`, and its members are exactly the files ``session.json``
refers to: no referenced file missing, no member it does not refer to.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.session.data import describe_demonstration, model_arrays
from studio.session.events import Event, record_event
from studio.session.jobs import state_file, trials_file
from studio.session.practice import trial_paths_file
from studio.session.records import check_job_record, check_session_record
from studio.session.session import Session
from studio.session.state import TASKS
from studio.sim.robot import ROBOTS
from studio.store.codec import loads_json, loads_json_lines


def check_archive_session(meta: dict[str, Any], members: Mapping[str, bytes]) -> None:
    """Refuse (:class:`InvalidInput`) an archive whose session.json or job files are not valid, or whose
    members are not exactly the files its session.json refers to."""
    name = "archive session.json"
    check_session_record(meta, name)
    if meta["robot"] not in ROBOTS or meta.get("task") not in (*TASKS, None):
        raise InvalidInput(f"{name}: robot {meta['robot']!r} or task {meta.get('task')!r} is unknown")
    kept = [*meta.get("demonstrations", []), *meta.get("deleted_demonstrations", [])]  # deleted: for undo
    required = {f"demonstrations/{k}.npz" for k in kept}
    required |= {f"reproductions/{r['id']}.npz" for r in meta.get("reproductions", [])}
    required |= {state_file(j) for j in meta.get("jobs", [])}
    optional = {trials_file(j) for j in meta.get("jobs", [])} | {
        trial_paths_file(j) for j in meta.get("jobs", [])
    }
    if meta.get("model") is not None:
        required.add("model.json")
        optional.add("ds_model.json")
    missing = sorted(required - set(members))
    extra = sorted(set(members) - required - optional)
    if missing or extra:
        raise InvalidInput(
            f"archive: members must be the files session.json refers to (missing {missing[:5]}, "
            f"not referred to {extra[:5]})",
            field="archive",
        )
    for job_id in meta.get("jobs", []):
        state = loads_json(members[state_file(job_id)], f"archive member {state_file(job_id)}")
        if isinstance(state, dict) and state.pop("trials_file", False):
            if trials_file(job_id) not in members:
                raise InvalidInput(f"archive: {trials_file(job_id)} is missing", field="archive")
            state["trials"] = loads_json_lines(members[trials_file(job_id)], trials_file(job_id))
        check_job_record(state, f"archive member {state_file(job_id)}")
        if state["id"] != job_id:
            raise InvalidInput(f"archive member {state_file(job_id)}: id {state['id']!r} is not {job_id!r}")


def rebuild_recording(session: Session) -> None:
    """Draw the session's files into its Rerun recording (robot, scene, demonstrations, model,
    reproductions, trials), as the commands that made them did; written before this returns."""
    recorder = session.recorder

    def draw(kind: str, data: dict[str, Any], arrays: Mapping[str, np.ndarray] | None = None) -> None:
        record_event(recorder, Event(kind, session.id, data, dict(arrays or {})))

    draw("session_configured", {"robot": session.robot, "arm": session.arm, "task": session.task})
    draw("scene_changed", session.scene_view())
    for k in sorted(session.demonstrations):
        demo = session.demonstrations[k]
        view = describe_demonstration(k, demo, arrays=False)
        keys = ("index", "samples", "duration", "source", "joint_names")
        arrays = {"t": demo.t, "joint_angles": demo.joint_angles, "hand_path": demo.hand_path}
        draw("demonstration_recorded", {key: view[key] for key in keys}, arrays)
    if session.model is not None and session.model_info is not None:
        draw("model_trained", session.model_info, model_arrays(session.model, session.scene))
    for view in session.reproductions:
        arrays, stored = session.store.load_array_bundle(session.id, f"reproductions/{view['id']}.npz")
        names = stored.get("joint_names") or [f"q{i}" for i in range(np.shape(arrays["joint_angles"])[-1])]
        draw("reproduction", {**view, "joint_names": names}, arrays)
    for job in session.jobs.list():
        for trial in job["trials"]:
            draw("trial", {"job": job["id"], **trial}, {"hand_path": np.zeros((0, 3))})
    recorder.flush()
