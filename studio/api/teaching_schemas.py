"""Bodies of the teaching loop's routes: the tasks' lessons, a demonstration's keep flag, the
alphas, the practice (pydantic v2; the shared bases are :mod:`studio.api.schemas`')."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, StrictBool

from studio.api.schemas import DemonstrationPublic, Public, Request, SessionPublic, TrialPublic


class LessonPublic(Public):
    name: str
    title: str = Field(description="the lesson's plain title")
    teach: str = Field(description="one line: what to teach")
    description: str
    method: str = Field(description="the reproduction method that suits the task in a session")
    components: int | str
    option: str | None
    variants: list[str]


class PracticePublic(Public):
    job: str
    method: str
    start: list[float] | None
    status: str | None
    success: bool
    best_trial: int | None
    reproduction_method: str
    applies: bool = Field(description='whether the practice plays the "ds" reproduction from its start now')
    playing: str = Field(description='"practised: <method>, job <id>" or "taught"')


class TrialPath(Public):
    index: int
    hand_path: list[list[float]] = Field(description="(T, 3) [m]")


class PracticeDetails(PracticePublic):
    trials: list[TrialPublic]
    best_hand_path: list[list[float]] | None = Field(description="the best trial's hand path [m]")
    trial_paths: list[TrialPath] = Field(description="the last trials' hand paths, oldest first")


class DemonstrationUpdate(Request):
    keep: StrictBool | None = Field(description="train on it whatever its check; null: as the check says")


class ModelUpdate(Request):
    alphas: Annotated[list[Annotated[float, Field(ge=0.0, le=1.0)]], Field(min_length=3, max_length=3)] = (
        Field(description="alpha_1..3 (joints, hand, objects) of (3.29); normalised to sum 1")
    )


class DemonstrationCheck(Public):
    reached: bool | None = Field(description="the task's success test on it; null for a free task")
    duration: float = Field(description="[s]")
    speed_peaks: int = Field(description="peaks of the hand speed (a smooth stroke has one)")
    smooth: bool
    keep: bool | None = Field(description="the learner's choice; null: as reached says")
    words: str


class CheckedDemonstrationPublic(DemonstrationPublic):
    robot: str | None = Field(None, description="the robot that recorded it")
    arm: str | None = None
    check: DemonstrationCheck | None = None
    used: bool | None = Field(None, description="whether the next training uses it")


class TeachingSessionPublic(SessionPublic):
    variant: str | None = None
    lesson: LessonPublic | None = None
    method: str = Field("gamma-ik", description="Try it's method (the last one used)")
    alphas: dict[str, Any] = Field(
        default_factory=dict, description="which methods use the alphas (3.29), which ignore them"
    )
    teaching: dict[str, Any] = Field(
        default_factory=dict, description="own demonstrations or imitation of another robot's, and which"
    )
    deleted_demonstrations: list[int] = Field(default_factory=list, description="restorable (undo)")
    practice: PracticePublic | None = None
    comparison: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="the last reproduction of each method"
    )
    left_out_objects: list[dict[str, str]] = Field(
        default_factory=list, description="after a robot change: the learner's objects that did not fit"
    )
