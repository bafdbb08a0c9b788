"""The records a session keeps on disk, as strict schemas: ``session.json`` and ``runs/<job>.json``.

Everything the studio later reads from these files is checked here, with strict types (no ``true`` for 1, no
``"200"`` for 200), when a session is listed, opened or imported; the API's response bodies
(:mod:`studio.api.schemas`) carry the same fields. A record that does not pass names the file and the field.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, ValidationError

from studio.exceptions import InvalidInput

Count = Annotated[StrictInt, Field(ge=0)]
Number = StrictFloat | StrictInt
"""A JSON number (an integer is a number; a bool is not)."""
JOB_ID = r"^[0-9a-f]{8}$"


class Record(BaseModel):
    """Base of the records: unknown fields are kept out, numbers are finite."""

    model_config = ConfigDict(extra="ignore", allow_inf_nan=False, strict=True)


class ObjectRecord(Record):
    name: str = Field(pattern=r"^[A-Za-z0-9_-]{1,32}$")
    kind: Literal["box", "obstacle", "dot", "forbidden"]
    position: list[Number] = Field(min_length=3, max_length=3)
    size: list[Number] = Field(min_length=3, max_length=3)


class SceneRecord(Record):
    schema_version: StrictInt
    objects: list[ObjectRecord] = Field(max_length=64)


class ModelRecord(Record):
    """``session.json``'s ``model``: the summary of the trained task model (what the API answers)."""

    components: dict[str, Count]
    bic: dict[str, dict[str, Number]]
    frame_weights: dict[str, Number]
    alphas: dict[str, Number]
    frames: list[str]
    n_demonstrations: Count
    demonstrations: list[Count]
    seed: Count
    duration: Number
    explanation: str
    trained: Number


class ReproductionRecord(Record):
    """One entry of ``session.json``'s ``reproductions``."""

    id: Count
    method: str
    arm: Literal["left", "right"]
    robot: str
    imitator: str | None = None
    H: Number
    H_per_frame: dict[str, Number]
    gamma: Number | None
    success: StrictBool
    reached_distance: Number
    goal: list[Number]
    collided_with: list[str]
    entered_forbidden: list[str]
    played: str = "taught"


class TrialRecord(Record):
    index: Count
    reward: Number
    success: StrictBool
    exploratory: StrictBool


class JobRecord(Record):
    """``runs/<job>.json``: one relearning run."""

    id: str = Field(pattern=JOB_ID)
    method: str
    budget: Annotated[StrictInt, Field(ge=1)]
    seed: Count
    options: dict[str, Any] = Field(default_factory=dict)
    status: Literal["running", "done", "cancelled", "failed", "interrupted"]
    reason: str | None
    error: str | None
    trials: list[TrialRecord]
    best_reward: Number | None
    best_trial: Count | None
    success: StrictBool
    best_hand_path: list[list[Number]] | None = None
    best_params: list[Number] | None = None
    created: Number
    finished: Number | None


class CheckRecord(Record):
    """``session.json``'s ``checks[k]``: the verdict on demonstration k (:mod:`studio.session.verdicts`)."""

    robot: str | None = None
    arm: Literal["left", "right"] | None = None
    reached: StrictBool | None
    duration: Number
    speed_peaks: Count
    smooth: StrictBool
    keep: StrictBool | None = None
    words: str


class PracticeRecord(Record):
    """``session.json``'s ``practice``: the job whose best trial plays "ds" in its situation."""

    job: str = Field(pattern=JOB_ID)
    method: str
    scene: SceneRecord
    start: list[Number] | None = None
    trained: Number | None = None


class SessionRecord(Record):
    """``session.json`` (after migration to the current schema version)."""

    schema_version: StrictInt
    id: str
    robot: str
    arm: Literal["left", "right"]
    task: str | None = None
    scene: SceneRecord
    created: Number
    updated: Number | None = None
    demonstrations: list[Count] = Field(default_factory=list)
    next_demonstration: Count = 0
    next_reproduction: Count = 0
    reproductions: list[ReproductionRecord] = Field(default_factory=list)
    model: ModelRecord | None = None
    jobs: list[Annotated[str, Field(pattern=JOB_ID)]] = Field(default_factory=list)
    record_each_drag: StrictBool = True
    variant: str | None = None
    method: str = "gamma-ik"
    checks: dict[str, CheckRecord] = Field(default_factory=dict)
    deleted_demonstrations: list[Count] = Field(default_factory=list)
    practice: PracticeRecord | None = None
    owner: Annotated[str, Field(pattern=r"^[0-9a-f]{32}$")] | None = None


def _problem(error: ValidationError) -> str:
    first = error.errors()[0]
    where = ".".join(str(p) for p in first.get("loc", ())) or "(top)"
    return f"{where}: {first.get('msg')} (got {str(first.get('input'))[:60]!r})"


def check_session_record(meta: Any, name: str) -> dict[str, Any]:
    """``meta`` if it is a valid ``session.json``, also in what its fields must agree on; else
    :class:`InvalidInput` naming ``name`` and the field."""
    try:
        record = SessionRecord.model_validate(meta)
    except ValidationError as error:
        raise InvalidInput(f"{name}: {_problem(error)}", field=name) from None
    problems = []
    if len(set(record.demonstrations)) != len(record.demonstrations):
        problems.append("demonstrations: an index is listed twice")
    if record.demonstrations and record.next_demonstration <= max(record.demonstrations):
        problems.append(f"next_demonstration: {record.next_demonstration} is not above every index")
    if set(record.deleted_demonstrations) & set(record.demonstrations):
        problems.append("deleted_demonstrations: an index is also listed as kept")
    ids = [r.id for r in record.reproductions]
    if len(set(ids)) != len(ids) or (ids and record.next_reproduction <= max(ids)):
        problems.append("reproductions: ids repeat or next_reproduction is not above them")
    if len(set(record.jobs)) != len(record.jobs):
        problems.append("jobs: a job is listed twice")
    if not math.isfinite(record.created):
        problems.append("created: not a finite time")
    if problems:
        raise InvalidInput(f"{name}: {'; '.join(problems)}", field=name)
    return meta


def check_job_record(state: Any, name: str) -> dict[str, Any]:
    """``state`` if it is a valid ``runs/<job>.json``; else :class:`InvalidInput` naming ``name``."""
    try:
        JobRecord.model_validate(state)
    except ValidationError as error:
        raise InvalidInput(f"{name}: {_problem(error)}", field=name) from None
    return state


def damaged_summary(session_id: str, reason: str, created: float) -> dict[str, Any]:
    """What the listing shows of a session that cannot be read: its id, when it was made and why it is
    damaged; it can be deleted."""
    return {
        "id": session_id,
        "robot": "",
        "arm": "",
        "task": None,
        "created": created,
        "scene": {"objects": []},
        "demonstrations": [],
        "recording": False,
        "model": None,
        "reproductions": 0,
        "jobs": [],
        "record_each_drag": False,
        "damaged": reason,
    }
