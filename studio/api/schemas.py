"""Request and response bodies of the HTTP API (pydantic v2), described in docs/api.md.

Requests forbid unknown fields and non-finite numbers, range-check every number and cap every array, so a
bad body is refused (422, naming the field) before it reaches a session. Units: SI, radians, world frame.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool

MAX_SAMPLES = 5000
"""Longest demonstration accepted by an upload (50 s at 100 Hz)."""
MAX_JOINTS = 16
NAME = r"^[A-Za-z0-9_-]{1,32}$"
JOINT_NAME = r"^[A-Za-z0-9_.-]{1,64}$"
FRAME = r"^(joints|hand|object:[A-Za-z0-9_-]{1,32})$"

Coordinate = Annotated[float, Field(ge=-5.0, le=5.0)]
Vector3 = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Extent = Annotated[float, Field(gt=0.005, lt=0.3)]
Angle = Annotated[float, Field(ge=-10.0, le=10.0)]
Seed = Annotated[int, Field(ge=0, le=2**31 - 1)]


class Request(BaseModel):
    """Base of every request body: unknown fields, NaN/infinity and values of another JSON type (`true` for
    1, `"200"` for 200; an integer is still a number) are refused."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class Public(BaseModel):
    """Base of every response body."""

    model_config = ConfigDict(extra="ignore")


# --- robots and sessions -------------------------------------------------------------------------------
class ArmPublic(Public):
    joint_names: list[str]
    lower: list[float] = Field(description="joint lower limits [rad]")
    upper: list[float] = Field(description="joint upper limits [rad]")
    velocity_limit: list[float] = Field(description="[rad/s]")
    shoulder: list[float] = Field(description="shoulder position at home [m]")


class RobotPublic(Public):
    name: str
    arms: dict[str, ArmPublic]
    table_height: float
    table_bounds: list[list[float]]


TaskName = Literal["box", "chess", "sugar", "bucket", "stirring", "dots"]


class SessionCreate(Request):
    robot: Literal["hoap3", "hoap2", "robota2"] = "hoap3"
    arm: Literal["left", "right"] = "right"
    task: TaskName | None = "box"


class SessionUpdate(Request):
    robot: Literal["hoap3", "hoap2", "robota2"] | None = Field(
        None, description="another robot: every demonstration stays, with the robot that made it"
    )
    arm: Literal["left", "right"] | None = None
    task: TaskName | Literal["none"] | None = Field(
        None, description='"none" for a free task, null to keep it'
    )
    variant: str | None = Field(
        None, pattern=NAME, description="the task's variant (stirring: A-D; dots: contralateral, ipsilateral)"
    )
    record_each_drag: StrictBool | None = Field(
        None, description="whether a drag of the hand in the studio records a demonstration; null keeps it"
    )


class ObjectIn(Request):
    name: str = Field(pattern=NAME)
    kind: Literal["box", "obstacle", "dot", "forbidden"]
    position: Vector3 = Field(description="centre in the world frame [m]; resting kinds snap onto the table")
    size: Annotated[list[Extent], Field(min_length=3, max_length=3)] = Field(description="full extents [m]")


class SceneIn(Request):
    objects: list[ObjectIn] = Field(max_length=32)


class ObjectPublic(Public):
    name: str
    kind: str
    position: list[float]
    size: list[float]


class ScenePublic(Public):
    objects: list[ObjectPublic]


class TrialPublic(Public):
    index: int
    reward: float
    success: bool
    exploratory: bool


class JobPublic(Public):
    id: str
    method: str
    budget: int
    seed: int
    status: Literal["running", "done", "cancelled", "failed", "interrupted"]
    reason: str | None
    error: str | None
    trials: list[TrialPublic]
    best_reward: float | None
    best_trial: int | None
    success: bool
    stop: str | None = None
    threshold: float | None = None
    trials_to_reached: int | None = Field(None, description="trials to the first that reached the goal")
    trials_to_threshold: int | None = Field(None, description="trials to the first reward above R_t")
    trials_to_convergence: int | None = Field(None, description="trials to the method's convergence")
    created: float
    finished: float | None


class BicCurvePublic(Public):
    k: list[int] = Field(description="each K tried, ascending (the K given alone, where one was given)")
    bic: list[float] = Field(description="BIC of each K, with the effective sample count n / tau (3.21)")
    chosen: int = Field(description="the K chosen: the lowest BIC, or the K given")


class ModelPublic(Public):
    components: dict[str, int] = Field(description="K of each frame's GMM")
    bic: dict[str, dict[str, float]] = Field(description="BIC of each K tried, per frame")
    bic_curve: dict[str, BicCurvePublic] = Field(
        default_factory=dict, description="per frame, the BIC curve over K and the K chosen (the Learn tab)"
    )
    frame_weights: dict[str, float] = Field(description="mean w_i (3.27) per frame, in [0, 1]")
    alphas: dict[str, float]
    frames: list[str]
    n_demonstrations: int
    demonstrations: list[int]
    seed: int
    duration: float
    explanation: str
    trained: float
    teaching: str | None = Field(None, description='"own" demonstrations or "imitation" of another robot\'s')


class SessionPublic(Public):
    id: str
    robot: str
    arm: str
    task: str | None
    created: float
    scene: ScenePublic
    demonstrations: list[int]
    recording: bool
    model: ModelPublic | None
    reproductions: int
    jobs: list[JobPublic]
    record_each_drag: bool
    damaged: str | None = Field(
        None, description="why the session cannot be read (it can only be deleted); null when it is whole"
    )
    owner_key: str | None = Field(
        None,
        description="only in the answer that created the session: the key that commands it (X-Owner-Key) "
        "when the studio has a token; keep it",
    )


# --- demonstrations ------------------------------------------------------------------------------------
class AutoDemonstrationsIn(Request):
    count: int = Field(4, ge=1, le=50)
    seed: Seed = 1


class ObjectPosition(Request):
    position: Vector3


class DemonstrationIn(Request):
    t: list[Annotated[float, Field(ge=0.0, le=600.0)]] = Field(
        min_length=10, max_length=MAX_SAMPLES, description="times [s], strictly increasing"
    )
    joint_names: list[Annotated[str, Field(pattern=JOINT_NAME)]] = Field(min_length=1, max_length=MAX_JOINTS)
    joint_angles: list[Annotated[list[Angle], Field(max_length=MAX_JOINTS)]] = Field(
        max_length=MAX_SAMPLES, description="(T, n) [rad], columns in the order of joint_names"
    )
    hand_path: list[Vector3] | None = Field(
        None, max_length=MAX_SAMPLES, description="(T, 3) [m]; forward kinematics when absent"
    )
    gripper: list[Literal[0, 1]] | None = Field(None, max_length=MAX_SAMPLES, description="1 = closed")
    keep: StrictBool | None = Field(None, description="train on it whatever its check; null: as checked")
    objects: dict[Annotated[str, Field(pattern=NAME)], ObjectPosition] = Field(
        default_factory=dict, max_length=32, description="object positions; default the scene's"
    )


class DemonstrationPublic(Public):
    index: int
    samples: int
    duration: float
    source: str
    joint_names: list[str]
    objects: dict[str, dict[str, list[float]]]
    hand_path: list[list[float]]
    t: list[float] | None = None
    joint_angles: list[list[float]] | None = None
    gripper: list[float] | None = None


class TargetIn(Request):
    position: Vector3
    dt: float = Field(0.05, ge=0.002, le=1.0, description="simulated time this target advances [s]")


class RecordingPublic(Public):
    recording: bool
    elapsed: float
    hand: list[float]
    joint_angles: list[float]


# --- learning ------------------------------------------------------------------------------------------
class ModelIn(Request):
    components: Annotated[int, Field(ge=1, le=10)] | Literal["auto"] = "auto"
    frames: list[Annotated[str, Field(pattern=FRAME)]] | None = Field(None, max_length=8)
    alphas: Annotated[list[Annotated[float, Field(ge=0.0, le=1.0)]], Field(min_length=3, max_length=3)] = [
        1 / 3,
        1 / 3,
        1 / 3,
    ]
    seed: Seed = 0


class StartIn(Request):
    joint_angles: list[Angle] | None = Field(None, max_length=MAX_JOINTS, description="start posture [rad]")


class ReproductionIn(Request):
    method: Literal["gamma-ik", "constraint-ik", "ds", "potential-field", "learned-ds"] = "gamma-ik"
    start: StartIn | None = Field(None, description="start posture of the reproducing (imitator's) arm")
    imitator: Literal["hoap3", "hoap2", "robota2"] | None = Field(
        None,
        description="robot that reproduces the task when it differs from the session's (the demonstrator): "
        "the demonstrations are retargeted to it (shoulder and elbow angles mapped to its joints and clipped "
        "to its limits, hand path and objects rescaled to its workspace, 3.4.1) and the task refitted with "
        'the session\'s training settings; methods "gamma-ik" and "constraint-ik"; null: the demonstrator',
    )


class ReproductionSummary(Public):
    id: int
    method: str
    arm: str
    robot: str = Field(description="the robot that reproduced: the imitator, or the session's robot")
    imitator: str | None = Field(
        None, description="the imitator robot, null when the demonstrator reproduced"
    )
    H: float = Field(description="cost H (3.29), in [0, 1]")
    H_per_frame: dict[str, float] = Field(description="H_f (3.26) per frame, on the robot that reproduced")
    gamma: float | None
    success: bool
    reached_distance: float = Field(description="distance of the simulated hand's end from the goal [m]")
    goal: list[float]
    collided_with: list[str]
    entered_forbidden: list[str]
    played: str = Field("taught", description='"practised: <method>, job <id>" or "taught"')


class ReproductionPublic(ReproductionSummary):
    joint_names: list[str]
    t: list[float]
    joint_angles: list[list[float]]
    hand_path: list[list[float]] = Field(description="planned hand path [m]")
    simulated_hand_path: list[list[float]] = Field(description="hand path of the simulated playback [m]")


class RelearningIn(Request):
    method: Literal["nac", "taguchi", "cmaes"] = "taguchi"
    budget: int = Field(
        30, ge=1, le=10_000, description="most rollouts (trials); the thesis capped runs at 10 000"
    )
    seed: Seed = 0
    start: StartIn | None = None
    stop_on_success: bool = True
    reward_threshold: Annotated[float, Field(ge=-1e9, le=1e9)] | None = None
    stop: Literal["reached", "threshold", "convergence"] | None = Field(
        None,
        description="stopping rule (4.5.5): the first trial that reaches the goal without contact, the first "
        "reward above R_t (4.35), or the method's convergence; null: stop_on_success / reward_threshold",
    )
    threshold: Annotated[float, Field(ge=-1e9, le=1e9)] | None = Field(
        None, description="R_t of (4.35); null: the task's (-35 for the box)"
    )


class HealthPublic(Public):
    status: Literal["ok"]
    version: str
