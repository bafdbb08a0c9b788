"""What the Python API gives back: reproductions and relearning results as numpy arrays."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

_REPRODUCTION_ARRAYS = ("t", "joint_angles", "hand_path", "simulated_hand_path")


@dataclass(frozen=True)
class Reproduction:
    """One reproduction of the task (:meth:`studio.Session.reproduce`).

    Attributes
    ----------
    id : int
        Its number in the session (``GET .../reproductions/{id}``).
    method : str
        "gamma-ik" (3.33-3.40), "constraint-ik" (3.47), "ds", "potential-field" or "learned-ds".
    success : bool
        The simulated hand ended at the goal without touching an obstacle or a forbidden volume.
    cost : float
        The cost H of (3.29), summed over the frames.
    t : ndarray (T,)
        Time [s].
    joint_angles : ndarray (T, n)
        The planned joint trajectory [rad].
    hand_path, simulated_hand_path : ndarray (T, 3)
        The planned hand path and the one the simulated arm followed [m], world frame.
    info : dict
        Everything else the session stored (H per frame, gamma, reached distance, collisions, ...).
    """

    id: int
    method: str
    success: bool
    cost: float
    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    simulated_hand_path: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> Reproduction:
        """From what :meth:`studio.session.session.Session.reproduce` returns (arrays as lists)."""
        arrays = {k: np.asarray(record[k], float) for k in _REPRODUCTION_ARRAYS}
        info = {k: v for k, v in record.items() if k not in _REPRODUCTION_ARRAYS}
        return cls(
            id=int(record["id"]),
            method=str(record["method"]),
            success=bool(record["success"]),
            cost=float(record["H"]),
            info=info,
            **arrays,
        )


@dataclass(frozen=True)
class RelearningResult:
    """A finished relearning job (:meth:`studio.Job.wait`).

    Attributes
    ----------
    id, method, status : str
        The job, its method ("nac", "taguchi", "cmaes") and how it ended ("done", "cancelled", "failed",
        "interrupted").
    success : bool
        The best trial reached the goal.
    best_reward : float or None
        The best trial's reward (4.6), None when no trial ran.
    rewards : ndarray (N,)
        The reward of every trial, in order.
    successes, exploratory : ndarray (N,) of bool
        Per trial: success, and whether it was an exploratory trial (not a candidate for the best).
    info : dict
        Everything else of the job's state (reason it stopped, error, seed, budget, times).
    """

    id: str
    method: str
    status: str
    success: bool
    best_reward: float | None
    rewards: np.ndarray
    successes: np.ndarray
    exploratory: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_state(cls, state: Mapping[str, Any]) -> RelearningResult:
        """From a job's state (:meth:`studio.session.session.Session.job`)."""
        trials = list(state.get("trials", []))
        return cls(
            id=str(state["id"]),
            method=str(state["method"]),
            status=str(state["status"]),
            success=bool(state.get("success", False)),
            best_reward=None if state.get("best_reward") is None else float(state["best_reward"]),
            rewards=np.array([t["reward"] for t in trials], float),
            successes=np.array([t["success"] for t in trials], bool),
            exploratory=np.array([t["exploratory"] for t in trials], bool),
            info={k: v for k, v in state.items() if k != "trials"},
        )
