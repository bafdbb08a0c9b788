"""The dynamical-system model of a reaching task, learned once from demonstrations (thesis 4.3-4.4, 5.2-5.4).

:class:`DSModel` holds every GMM the reproductions of chapters 4 and 5 need:

- joint space (chapter 4): a GMM on [t, theta.] of the arm's joints, whose GMR velocity profile theta.^m(t)
  modulates the VITE DS toward the goal posture (4.3); its output means are what relearning changes;
- Cartesian hand space (chapter 5): a GMM on [t, x.] (the same modulation in hand space), the GMMs on
  [t, x - x_0] (start frame) and [t, x - x^g] (goal frame) whose product (5.2.2) is the attractor
  trajectory of the potential field, and a GMM on [x - x^g, x., x..] for the learned DS (5.6-5.10).

The goal point is learned too: the mean of the hand's final position relative to the goal object, over the
demonstrations (for the box task, about 5 cm above the rim over the box centre).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from studio.exceptions import DemonstrationError, InvalidInput, ModelError
from studio.learn.gmm import GMM
from studio.learn.gmr import gmr
from studio.learn.improve.policy import GMRPolicy
from studio.learn.potential import two_frame_trajectory
from studio.learn.task_model import DemoArrays, TaskModel

SCHEMA_VERSION = 1
GMM_FIELDS: tuple[str, ...] = ("joint_speed", "hand_speed", "start_frame", "goal_frame", "learned")


@dataclass(frozen=True, eq=False)
class DSModel:
    """GMMs and constants of the DS reproductions, JSON-serialisable with :meth:`to_dict`.

    Attributes
    ----------
    dt : float
        Time step of the profiles [s].
    duration : float
        T, length of the demonstrated motion [s]; the profiles have ``round(duration / dt)`` steps.
    joint_speed : GMM
        On [t, theta. (n)] [s, rad/s] (4.3).
    hand_speed : GMM
        On [t, x. (3)] [s, m/s].
    start_frame, goal_frame : GMM
        On [t, x - x_0] and [t, x - x^g] [s, m] (5.2.2).
    learned : GMM
        On [x - x^g, x., x..] [m, m/s, m/s^2] (5.6).
    goal : str
        Name of the goal object.
    goal_offset : ndarray of shape (3,)
        Mean final hand position relative to the goal object's centre [m].
    end_posture : ndarray of shape (n,)
        Mean final joint posture [rad], the seed of the goal posture's IK.
    start_posture : ndarray of shape (n,)
        Mean initial joint posture [rad], the default start.
    joint_names : tuple of str
    """

    dt: float
    duration: float
    joint_speed: GMM
    hand_speed: GMM
    start_frame: GMM
    goal_frame: GMM
    learned: GMM
    goal: str
    goal_offset: np.ndarray
    end_posture: np.ndarray
    start_posture: np.ndarray
    joint_names: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        """Number of steps of the learned profiles, round(T / dt)."""
        return int(round(self.duration / self.dt))

    @property
    def times(self) -> np.ndarray:
        """Time of each profile step, (n_steps,) [s]."""
        return np.arange(self.n_steps) * self.dt

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (schema_version 1) that :meth:`from_dict` restores exactly."""
        return {
            "schema_version": SCHEMA_VERSION,
            "type": "DSModel",
            "dt": self.dt,
            "duration": self.duration,
            **{name: getattr(self, name).to_dict() for name in GMM_FIELDS},
            "goal": self.goal,
            "goal_offset": self.goal_offset.tolist(),
            "end_posture": self.end_posture.tolist(),
            "start_posture": self.start_posture.tolist(),
            "joint_names": list(self.joint_names),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> DSModel:
        """Inverse of :meth:`to_dict`; a wrong schema raises :class:`InvalidInput`."""
        if data.get("schema_version") != SCHEMA_VERSION or data.get("type") != "DSModel":
            raise InvalidInput(
                f"model: schema_version must be {SCHEMA_VERSION} and type 'DSModel'", field="model"
            )
        return cls(
            dt=float(data["dt"]),
            duration=float(data["duration"]),
            **{name: GMM.from_dict(data[name]) for name in GMM_FIELDS},
            goal=str(data["goal"]),
            goal_offset=np.asarray(data["goal_offset"], float),
            end_posture=np.asarray(data["end_posture"], float),
            start_posture=np.asarray(data["start_posture"], float),
            joint_names=tuple(data["joint_names"]),
        )


def _resampled(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, float).reshape(len(t), -1)
    return np.column_stack([np.interp(times, t, values[:, j]) for j in range(values.shape[1])])


def fit_ds_model(
    demonstrations: Sequence[Any],
    *,
    goal: str = "box",
    n_components: int = 5,
    dt: float = 0.01,
    n_samples: int = 50,
    seed: int = 0,
) -> DSModel:
    """Fit the :class:`DSModel` of chapters 4-5 on demonstrations of a reaching task.

    Parameters
    ----------
    demonstrations : sequence of Demonstration
        Anything with ``t`` (T,), ``joint_angles`` (T, n), ``hand_path`` (T, 3) and ``objects[goal]`` (T, 3);
        speeds and accelerations are taken by finite differences on the positions.
    goal : str, default="box"
        Object the hand reaches; its position at the end defines the goal frame.
    n_components : int, default=5
        K of every GMM (fixed, so the number of relearned parameters is K x d).
    dt : float, default=0.01
        Step of the learned profiles [s].
    n_samples : int, default=50
        Samples per demonstration used to fit (autocorrelated samples make EM over-confident).
    seed : int, default=0
        EM initialisation seed.
    """
    if len(demonstrations) < 1:
        raise DemonstrationError("demonstrations: at least 1 is needed", field="demonstrations")
    missing = [i for i, d in enumerate(demonstrations) if goal not in d.objects]
    if missing:
        raise DemonstrationError(
            f"demonstrations {missing} do not record the goal object {goal!r}", field="goal"
        )
    duration = float(np.mean([d.t[-1] - d.t[0] for d in demonstrations]))
    if not duration > 10 * dt:
        raise DemonstrationError(f"demonstrations last {duration:.3f} s, need > {10 * dt} s", field="t")
    times = np.linspace(0.0, duration, n_samples)
    joint_rows, hand_rows, start_rows, goal_rows, learned_rows = [], [], [], [], []
    offsets, ends, starts = [], [], []
    for demo in demonstrations:
        t = np.asarray(demo.t, float) - demo.t[0]
        q = np.asarray(demo.joint_angles, float)
        x = np.asarray(demo.hand_path, float)
        goal_point = np.asarray(demo.objects[goal], float)[-1]
        dq, dx = np.gradient(q, t, axis=0), np.gradient(x, t, axis=0)
        ddx = np.gradient(dx, t, axis=0)
        joint_rows.append(np.column_stack([times, _resampled(t, times, dq)]))
        hand_rows.append(np.column_stack([times, _resampled(t, times, dx)]))
        start_rows.append(np.column_stack([times, _resampled(t, times, x - x[0])]))
        goal_rows.append(np.column_stack([times, _resampled(t, times, x - x[-1])]))
        learned_rows.append(_resampled(t, times, np.column_stack([x - x[-1], dx, ddx])))
        offsets.append(x[-1] - goal_point)
        ends.append(q[-1])
        starts.append(q[0])
    groups = np.repeat(np.arange(len(demonstrations)), n_samples)

    def fit(rows: list[np.ndarray], time_column: int | None = 0) -> GMM:
        gmm = GMM(n_components, time_column=time_column, random_state=seed, samples_per_demo=n_samples)
        with threadpool_limits(1):  # BLAS threads on small matrices cost 50x more than they save
            return gmm.fit(np.vstack(rows), groups=groups)

    return DSModel(
        dt=float(dt),
        duration=duration,
        joint_speed=fit(joint_rows),
        hand_speed=fit(hand_rows),
        start_frame=fit(start_rows),
        goal_frame=fit(goal_rows),
        learned=fit(learned_rows, None),
        goal=goal,
        goal_offset=np.mean(offsets, axis=0),
        end_posture=np.mean(ends, axis=0),
        start_posture=np.mean(starts, axis=0),
        joint_names=tuple(getattr(demonstrations[0], "joint_names", ())),
    )


def ds_model_from_task_model(task_model: TaskModel, *, goal: str = "box", n_components: int = 5) -> DSModel:
    """A :class:`DSModel` fitted on the generalised motion (GMR means) of a chapter-3 :class:`TaskModel`.

    Used when only the task model is stored: its "joints", "hand" and "object:<goal>" frames give one
    demonstration-like trajectory (the goal object's position is x - y, averaged over time).
    """
    needed = ("joints", "hand", f"object:{goal}")
    missing = [f for f in needed if f not in task_model.generalized]
    if missing:
        raise ModelError(f"model: the task model lacks frame(s) {missing}; fit it with frames {list(needed)}")
    generalized = task_model.generalized
    hand = generalized["hand"].mean
    box = np.mean(hand - generalized[f"object:{goal}"].mean, axis=0)
    demo = DemoArrays(
        t=np.asarray(task_model.t, float),
        joint_angles=generalized["joints"].mean,
        hand_path=hand,
        objects={goal: np.tile(box, (len(hand), 1))},
    )
    return fit_ds_model([demo], goal=goal, n_components=n_components)


def as_ds_model(model: Any, demonstrations: Sequence[Any] | None, goal: str) -> DSModel:
    """The :class:`DSModel` to use: ``model`` itself, one converted from a :class:`TaskModel` or a dict, or
    one fitted on ``demonstrations``."""
    if isinstance(model, DSModel):
        return model
    if isinstance(model, TaskModel):
        return ds_model_from_task_model(model, goal=goal)
    if isinstance(model, Mapping):
        return DSModel.from_dict(model)
    if model is not None:
        raise InvalidInput(f"model: a DSModel, TaskModel or dict, got {type(model).__name__}", field="model")
    if not demonstrations:
        raise ModelError("model: give a model or demonstrations to fit one on")
    return fit_ds_model(demonstrations, goal=goal)


def speed_policy(gmm: GMM, times: np.ndarray) -> GMRPolicy:
    """The GMR velocity profile xi.^m(t) (T, d) of a GMM on [t, xi.] as a :class:`GMRPolicy` (4.3, 4.12)."""
    outputs = range(1, gmm.means_.shape[1])
    return GMRPolicy.from_gmr(gmr(gmm, times, [0], outputs), gmm.means_[:, 1:])


def attractor_trajectory(
    model: DSModel, start: np.ndarray, goal: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """xi^m(t) (T, 3) of the moving attractor, the product of the start-frame and goal-frame GMRs (5.2.2),
    and its gain d xi^m / d x^g = Sigma(t) Sigma_g(t)^-1 (T, 3, 3) on the goal frame's origin."""
    frames = [gmr(g, model.times, [0], [1, 2, 3]) for g in (model.start_frame, model.goal_frame)]
    mean, covariance = two_frame_trajectory(
        [f.mean for f in frames], [f.covariance for f in frames], [np.asarray(start), np.asarray(goal)]
    )
    return mean, covariance @ np.linalg.inv(frames[1].covariance)
