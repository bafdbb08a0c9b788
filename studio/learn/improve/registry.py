"""The relearning methods by name, and :func:`run`: one call for any of them (thesis 4.5, 4.7; CMA-ES).

The methods import :mod:`~studio.learn.improve.base` (the problem protocols, the trial recorder); this module
imports the methods, so nothing imports in a circle.
"""

from __future__ import annotations

import inspect
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.improve.base import Recorder, RelearningProblem, RelearningResult, StopRelearning, Trial
from studio.learn.improve.cmaes import run_cmaes
from studio.learn.improve.nac import run_nac
from studio.learn.improve.taguchi import run_taguchi

Method = Callable[..., str]


REGISTRY: dict[str, Method] = {"nac": run_nac, "taguchi": run_taguchi, "cmaes": run_cmaes}
"""The relearning methods by name: each takes a :class:`~studio.learn.improve.base.Recorder` and its settings,
runs trials through it and returns why it stopped."""

METHODS: tuple[str, ...] = tuple(REGISTRY)


def run(
    method: str,
    problem: RelearningProblem,
    budget: int,
    seed: int,
    on_trial: Callable[[Trial], None] | None = None,
    cancel: threading.Event | None = None,
    *,
    stop_on_success: bool = True,
    reward_threshold: float | None = None,
    stop_if_first_succeeds: bool = False,
    **settings: Any,
) -> RelearningResult:
    """Relearn ``problem``'s parameters with ``method`` in at most ``budget`` rollouts.

    Parameters
    ----------
    method : {"nac", "taguchi", "cmaes"}
    problem : RelearningProblem
        ``explore`` is used by "nac" when present; ``rollout_batch`` by "taguchi" and "cmaes".
    budget : int
        Maximum number of rollouts (trials), >= 1.
    seed : int
        Seed of every random draw: the same seed gives the same history.
    on_trial : callable, optional
        Called with each :class:`Trial` right after its rollout.
    cancel : threading.Event, optional
        Checked before every trial; when set the run ends with reason "cancelled", keeping the best so far.
    stop_on_success : bool, default=True
        End at the first noise-free successful trial (the distance criterion of 4.5.5). The first trial uses
        the unmodified parameters, so a plain DS that succeeds ends the run at once.
    reward_threshold : float, optional
        R_t of (4.35): end when a noise-free trial's reward exceeds it.
    stop_if_first_succeeds : bool, default=False
        With ``stop_on_success`` off, still end at once when the first trial succeeds: the plain DS needs no
        relearning (4.6), so the run improves only what failed.
    **settings
        Method settings, see :func:`~studio.learn.improve.nac.run_nac`,
        :func:`~studio.learn.improve.taguchi.run_taguchi`, :func:`~studio.learn.improve.cmaes.run_cmaes`.

    Returns
    -------
    RelearningResult
        ``reason`` is one of "success", "reward threshold", "converged", "budget", "cancelled".
    """
    methods = REGISTRY
    if method not in methods:
        raise InvalidInput(f"method must be one of {METHODS}, got {method!r}", field="method")
    if isinstance(budget, bool) or not isinstance(budget, int | np.integer) or budget < 1:
        raise InvalidInput(f"budget must be an integer >= 1 (rollouts), got {budget!r}", field="budget")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidInput(f"seed must be an integer >= 0, got {seed!r}", field="seed")
    accepted = set(inspect.signature(methods[method]).parameters) - {"recorder"}
    unknown = sorted(set(settings) - accepted)
    if unknown:
        raise InvalidInput(
            f"unknown settings {unknown} for {method!r}; accepted: {sorted(accepted)}", field="settings"
        )
    recorder = Recorder(
        problem,
        int(budget),
        np.random.default_rng(seed),
        on_trial=on_trial,
        cancel=cancel,
        stop_on_success=stop_on_success,
        reward_threshold=reward_threshold,
    )
    try:
        if recorder.evaluate(problem.initial_parameters()).success and stop_if_first_succeeds:
            raise StopRelearning("success")
        reason = methods[method](recorder, **settings)
    except StopRelearning as stop:
        reason = stop.reason
    return recorder.result(reason, int(seed), method)
