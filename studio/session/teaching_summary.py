"""The teaching loop's part of a session's summary, computed from ``session.json`` alone: the same for an
open session and for one at rest in the listing (:mod:`studio.session.listing`), so a reload shows the
lesson, Try it's method, which demonstrations teach, the practice and the last comparison as they were.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from studio.session.practice import StateOf, comparison, practice_view
from studio.session.teaching import teaching_view
from studio.tasks.lessons import get_lesson

DEFAULT_METHOD = "gamma-ik"
"""Try it's method until the learner picks another: it weighs the frames by the alphas (3.29)."""
ALPHA_METHODS = ("gamma-ik", "constraint-ik")
"""Methods whose cost weighs the frames by alpha_1..3 (3.29), so ``set_alphas`` changes what they do; "ds"
and "learned-ds" follow the speed profile and the goal frame only, "potential-field" its own weights (5.1)."""
IGNORING_ALPHAS = ("ds", "potential-field", "learned-ds")


def owners_in(meta: Mapping[str, Any]) -> dict[int, tuple[str, str]]:
    """The robot and arm of each demonstration as ``session.json`` records them in its checks (a
    demonstration from before the checks: the session's own robot and arm, the only ones it allowed)."""
    checks = meta.get("checks", {})
    own = (meta["robot"], meta["arm"])
    return {
        int(k): (checks[str(k)].get("robot", own[0]), checks[str(k)].get("arm", own[1]))
        if str(k) in checks
        else own
        for k in meta.get("demonstrations", [])
    }


def teaching_fields(meta: Mapping[str, Any], state_of: StateOf) -> dict[str, Any]:
    """The summary's ``variant``, ``lesson``, ``method``, ``alphas``, ``teaching``,
    ``deleted_demonstrations``, ``practice`` and ``comparison`` from ``session.json``'s ``meta``;
    ``state_of(job_id)`` gives a job's full state."""
    task = meta.get("task")
    lesson = None if task is None else get_lesson(task)
    checks = {int(k): v for k, v in meta.get("checks", {}).items()}
    return {
        "variant": None if lesson is None else lesson.check_variant(meta.get("variant")),
        "lesson": None if lesson is None else lesson.view(),
        "method": meta.get("method", DEFAULT_METHOD),
        "alphas": {
            "used_by": list(ALPHA_METHODS),
            "ignored_by": list(IGNORING_ALPHAS),
            "default_method": DEFAULT_METHOD,
        },
        "teaching": teaching_view(owners_in(meta), checks, meta["robot"], meta["arm"]),
        "deleted_demonstrations": sorted(meta.get("deleted_demonstrations", [])),
        "practice": practice_view(meta.get("practice"), state_of, meta["scene"], meta.get("model")),
        "comparison": comparison(meta.get("reproductions", [])),
    }
