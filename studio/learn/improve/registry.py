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
from studio.learn.improve.base import RelearningProblem, RelearningResult, Trial
from studio.learn.improve.cmaes import run_cmaes
from studio.learn.improve.nac import run_nac
from studio.learn.improve.recorder import Recorder, StopRelearning
from studio.learn.improve.taguchi import run_taguchi

Method = Callable[..., str]


REGISTRY: dict[str, Method] = {"nac": run_nac, "taguchi": run_taguchi, "cmaes": run_cmaes}
"""The relearning methods by name: each takes a :class:`~studio.learn.improve.recorder.Recorder` and its
settings, runs trials through it and returns why it stopped."""

METHODS: tuple[str, ...] = tuple(REGISTRY)


def run(
    method: str,
    problem: RelearningProblem,
    budget: int,
    seed: int,
    on_trial: Callable[[Trial], None] | None = None,
    cancel: threading.Event | None = None,
    *,
    stop: str | None = None,
    threshold: float | None = None,
    stop_if_first_succeeds: bool = False,
    stop_on_success: bool | None = None,
    reward_threshold: float | None = None,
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
    stop : {"reached", "threshold", "convergence"}, optional
        The stopping rule (4.5.5): "reached" ends at the first noise-free trial that reaches the goal without
        contact (the first trial uses the unmodified parameters, so a plain DS that succeeds ends the run at
        once); "threshold" at the first noise-free reward above R_t (4.35); "convergence" when the method's
        convergence test holds (4.34, 4.48, pycma's). Taguchi and CMA-ES end only after a whole iteration or
        generation. Default "reached" (or the older spelling below).
    threshold : float, optional
        R_t of (4.35); default the problem's ``reward_threshold`` attribute when it has one (the task's R_t).
        The trials to R_t are counted whatever the rule.
    stop_if_first_succeeds : bool, default=False
        With "threshold" or "convergence", still end at once when the first trial succeeds: the plain DS
        needs no relearning (4.6), so the run improves only what failed.
    stop_on_success, reward_threshold : optional
        The older spelling: ``stop_on_success=False`` is "threshold" when ``reward_threshold`` (R_t) is
        given, else "convergence"; True is "reached".
    **settings
        Method settings, see :func:`~studio.learn.improve.nac.run_nac`,
        :func:`~studio.learn.improve.taguchi.run_taguchi`, :func:`~studio.learn.improve.cmaes.run_cmaes`.

    Returns
    -------
    RelearningResult
        ``reason`` is one of "success", "reward threshold", "converged", "budget", "cancelled"; the trials
        to the first reached trial, to R_t and to convergence are counted separately.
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
    if stop is None:
        stop = "reached" if stop_on_success in (None, True) else "convergence"
        stop = "threshold" if stop == "convergence" and reward_threshold is not None else stop
    if threshold is None:
        threshold = reward_threshold
    if threshold is None:
        threshold = getattr(problem, "reward_threshold", None)
    recorder = Recorder(
        problem,
        int(budget),
        np.random.default_rng(seed),
        on_trial=on_trial,
        cancel=cancel,
        stop=stop,
        threshold=None if threshold is None else float(threshold),
    )
    try:
        if recorder.evaluate(problem.initial_parameters()).success and stop_if_first_succeeds:
            raise StopRelearning("success")
        reason = methods[method](recorder, **settings)
        if reason == "converged":
            recorder.converged()
    except StopRelearning as ending:
        reason = ending.reason
    return recorder.result(reason, int(seed), method)
