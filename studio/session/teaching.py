"""Which demonstrations teach the session's robot: its own, or those of another robot or arm through the
correspondence map (3.4.1); a demonstration that failed its check is left out unless the learner keeps it.

Every demonstration belongs to the robot and arm that recorded it (``Demonstration.robot``, ``.arm``), so
switching robot or arm keeps them all: the new arm trains on its own set once it has one, and until then
imitates the others: the other arm's mirrored about the sagittal plane (:meth:`Demonstration.mirror`,
3.4.3), another robot's retargeted (:func:`studio.arm.imitation.retargeted`).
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


def owners_of(demonstrations: Mapping[int, Demonstration]) -> dict[int, tuple[str, str]]:
    """The robot and arm that recorded each demonstration."""
    return {k: (d.robot, d.arm) for k, d in demonstrations.items()}


def training_keys(
    owners: Mapping[int, tuple[str, str]], checks: Mapping[int, Any], robot: str, arm: str
) -> tuple[str, list[int]]:
    """``(mode, keys)`` for demonstrations recorded by ``owners[k] = (robot, arm)``: "own" and the usable
    ones of ``robot``'s ``arm`` if there are any, else "imitation" and the usable ones of other robots and
    arms, else "none" and no keys."""
    kept = [k for k in sorted(owners) if usable(checks.get(k))]
    own = [k for k in kept if owners[k] == (robot, arm)]
    if own:
        return "own", own
    return ("imitation", kept) if kept else ("none", [])


def training_set(
    demonstrations: Mapping[int, Demonstration], keys: list[int], robot: str, arm: str
) -> list[Demonstration | DemoArrays]:
    """The demonstrations ``keys`` as ``robot``'s ``arm`` sees them: the other arm's mirrored (3.4.3),
    another robot's retargeted (3.4.1)."""
    the_arm = load_robot(robot).arm(arm)
    out: list[Demonstration | DemoArrays] = []
    for k in keys:
        demo = demonstrations[k]
        demo = demo if demo.arm == arm else demo.mirror()
        out.append(demo if demo.robot == robot else retargeted(demo, the_arm))
    return out


def teaching_view(
    owners: Mapping[int, tuple[str, str]], checks: Mapping[int, Any], robot: str, arm: str
) -> dict[str, Any]:
    """Which demonstrations the next training uses, whose they are, and which are left out, in words."""
    mode, keys = training_keys(owners, checks, robot, arm)
    by_robot: dict[str, list[int]] = {}
    for k in sorted(owners):
        by_robot.setdefault("/".join(owners[k]), []).append(k)
    left_out = [k for k in sorted(owners) if not usable(checks.get(k))]
    sources = sorted({f"{owners[k][0]}'s {owners[k][1]} arm" for k in keys})
    words = {
        "own": f"{robot}'s {arm} arm learns from its own {len(keys)} demonstration(s).",
        "imitation": f"{robot}'s {arm} arm has no demonstrations of its own yet: it imitates the "
        f"{len(keys)} of {', '.join(sources)} through the correspondence map; one shown on it starts its "
        "own set.",
        "none": f"{robot}'s {arm} arm has nothing to learn from yet: show it the task.",
    }[mode]
    return {"mode": mode, "trained_on": keys, "left_out": left_out, "by_robot": by_robot, "words": words}
