"""Which demonstrations teach the session's robot: its own, or those of another robot through the
correspondence map (3.4.1); a demonstration that failed its check is left out unless the learner keeps it.

Every demonstration belongs to the robot and arm that recorded it (``Demonstration.robot``, ``.arm``), so
switching robot keeps them all: the new robot trains on its own set once it has one, and until then
reproduces the others' through :func:`studio.arm.imitation.retargeted` (same arm side only).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from studio.arm.imitation import retargeted
from studio.demos.demonstration import Demonstration
from studio.learn.task_model import DemoArrays
from studio.sim.robot import load_robot

MODES = ("own", "imitation", "none")


def usable(check: Mapping[str, Any] | None) -> bool:
    """Whether a demonstration with this :func:`~studio.session.verdicts.check_demonstration` verdict
    trains the model: the learner's ``keep`` (true or false) when given, else whether it reached the goal
    (no check, or a free task: kept)."""
    if check is None:
        return True
    keep = check.get("keep")
    return bool(check.get("reached") is not False) if keep is None else bool(keep)


def training_keys(
    demonstrations: Mapping[int, Demonstration], checks: Mapping[int, Any], robot: str, arm: str
) -> tuple[str, list[int]]:
    """``(mode, keys)``: "own" and the usable demonstrations of ``robot``'s ``arm`` if there are any, else
    "imitation" and those of the same arm of other robots, else "none" and no keys."""
    kept = {k: d for k, d in sorted(demonstrations.items()) if usable(checks.get(k))}
    own = [k for k, d in kept.items() if (d.robot, d.arm) == (robot, arm)]
    if own:
        return "own", own
    others = [k for k, d in kept.items() if d.arm == arm]
    return ("imitation", others) if others else ("none", [])


def training_set(
    demonstrations: Mapping[int, Demonstration], keys: list[int], robot: str, arm: str
) -> list[Demonstration | DemoArrays]:
    """The demonstrations ``keys`` as ``robot``'s ``arm`` sees them (others' retargeted, 3.4.1)."""
    the_arm = load_robot(robot).arm(arm)
    out: list[Demonstration | DemoArrays] = []
    for k in keys:
        demo = demonstrations[k]
        out.append(demo if demo.robot == robot else retargeted(demo, the_arm))
    return out


def teaching_view(
    demonstrations: Mapping[int, Demonstration], checks: Mapping[int, Any], robot: str, arm: str
) -> dict[str, Any]:
    """Which demonstrations the next training uses, whose they are, and which are left out, in words."""
    mode, keys = training_keys(demonstrations, checks, robot, arm)
    by_robot: dict[str, list[int]] = {}
    for k, d in sorted(demonstrations.items()):
        by_robot.setdefault(f"{d.robot}/{d.arm}", []).append(k)
    left_out = [k for k in sorted(demonstrations) if not usable(checks.get(k))]
    sources = sorted({f"{demonstrations[k].robot}" for k in keys})
    words = {
        "own": f"{robot} learns from its own {len(keys)} demonstration(s).",
        "imitation": f"{robot} has no demonstrations of its own yet: it imitates the {len(keys)} of "
        f"{', '.join(sources)} through the correspondence map; one shown on {robot} starts its own set.",
        "none": f"{robot}'s {arm} arm has nothing to learn from yet: show it the task.",
    }[mode]
    return {
        "mode": mode,
        "trained_on": keys,
        "left_out": left_out,
        "by_robot": by_robot,
        "words": words,
    }
