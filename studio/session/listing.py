"""A session's line in the listing, read from its files without opening it (no demonstrations, model,
recorder or simulation are loaded): what start-up reads for each session of the folder."""

from __future__ import annotations

from typing import Any

from studio.exceptions import InvalidInput
from studio.session.job import PRIVATE
from studio.session.jobs import read_job
from studio.session.records import check_session_record
from studio.session.state import TASKS
from studio.session.teaching_summary import teaching_fields
from studio.sim.robot import ROBOTS
from studio.store.folder import Store


def disk_summary(store: Store, session_id: str) -> dict[str, Any]:
    """The summary :meth:`~studio.session.state.SessionState.summary` gives of a session at rest, from its
    ``session.json`` and ``runs/`` (checked as :mod:`studio.session.records` says)."""
    name = f"{session_id}/session.json"
    meta = check_session_record(store.load_meta(session_id), name)
    if meta["robot"] not in ROBOTS or meta.get("task") not in (*TASKS, None):
        raise InvalidInput(f"{name}: robot {meta['robot']!r} or task {meta.get('task')!r} is unknown")
    jobs, states = [], {}
    for job_id in meta.get("jobs", []):
        _, state = read_job(store, session_id, job_id)
        states[job_id] = state
        jobs.append({k: v for k, v in state.items() if k not in PRIVATE})
    return {
        "id": session_id,
        "robot": meta["robot"],
        "arm": meta["arm"],
        "task": meta.get("task"),
        "created": float(meta["created"]),
        "scene": {"objects": list(meta["scene"]["objects"])},
        "demonstrations": sorted(meta.get("demonstrations", [])),
        "recording": False,
        "model": meta.get("model"),
        "reproductions": len(meta.get("reproductions", [])),
        "jobs": sorted(jobs, key=lambda j: j["created"]),
        "record_each_drag": meta.get("record_each_drag", True),
        "owner": meta.get("owner"),
        **teaching_fields(meta, states.get),
    }
