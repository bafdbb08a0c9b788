"""What the studio says in its status line: a reproduction's result, a practice's outcome and its curve.

Pure functions from the session's records (dicts) to plain sentences; :mod:`studio.ui.actions` and
:mod:`studio.ui.practise` put them on the panel.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from studio.session.practice import TAUGHT
from studio.session.teaching_summary import ALPHA_METHODS
from studio.sim.contacts import part_words
from studio.tasks.lessons import get_lesson
from studio.ui.panels import HINT, IMITATOR_LABELS, RELEARNING_LABELS, VARIANT_WORDS, frame_words, plural

OUT_OF_REACH = "The box is out of the arm's reach: move it closer to the robot."
REACHED = 0.02
"""A hand that ends closer than this to the goal [m] got there; a contact is then why it failed."""


def label_of(mapping: dict[str, Any], value: Any) -> str:
    """The dropdown label of ``value`` in ``mapping`` (label -> value)."""
    return next(label for label, v in mapping.items() if v == value)


def curve_data(rewards: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Trial numbers, rewards and the best reward so far (the curve that rises as it learns)."""
    r = np.asarray(rewards, float)
    return np.arange(r.size, dtype=float), r, np.maximum.accumulate(r)


def curve_title(rewards: list[float]) -> str:
    """The reward curve's title with its last and best values (the numbers without hovering)."""
    return f"Reward per trial, higher is better (last {rewards[-1]:.1f}, best {max(rewards):.1f})"


def plain_error(error: str | None) -> str:
    """A failed job's error as a sentence that says what to do."""
    text = str(error or "")
    if "out of reach" in text:
        return OUT_OF_REACH
    if "lacks frame(s) ['object:box']" in text:  # the practised motion is pulled to a box (4.3)
        return "Practice needs a box to aim at; this task has none, so it cannot practise yet."
    if "touches" in text or "enclose" in text:
        detail = text.split(": ", 1)[-1]
        return f"The arm cannot start from here ({detail}): press **New start** or move the obstacle."
    return f"Practice stopped with an error: {text or 'unknown'}."


def touched_words(touched: list[str] | tuple[str, ...]) -> str:
    """What the arm touched during a reproduction, said as allowed (the box it reaches into) or not."""
    if not touched:
        return ""
    allowed = [t for t in touched if t.startswith("box")]
    bad = [t for t in touched if not t.startswith("box")]
    text = f" It bumped into the {', the '.join(bad)}, which counts as a failure." if bad else ""
    if allowed:
        text += f" It brushed the {', the '.join(allowed)}'s wall (allowed)."
    return text


def task_hint(task: str | None) -> str:
    """The first status line: what to teach for ``task`` (its lesson's words) and how."""
    if task in (None, "box"):
        return HINT
    lesson = get_lesson(task)
    return (
        f"**{lesson.title}.** {lesson.teach} **Grab the robot's hand** (the white ball on it) and move it: "
        "each drag is one demonstration. Or press **Show me** to watch the robot's teacher do it."
    )


def variant_words(variant: str) -> str:
    """A task variant in plain words ("across the body", "place A")."""
    return VARIANT_WORDS.get(variant, f"place {variant}")


def result_words(data: dict[str, Any], teacher: str, goal: str = "the box") -> str:
    """A reproduction's result ``data`` in plain words, numbered ("Try 3: ...") so that a repeated Try it
    shows that it ran; ``teacher`` is the demonstrator robot's name, ``goal`` what the task reaches."""
    touched = data.get("collided_with") or []
    if data.get("out_of_reach"):
        verdict = OUT_OF_REACH
    elif data["success"]:
        verdict = "It worked."
    elif data["reached_distance"] < REACHED and any(not t.startswith("box") for t in touched):
        verdict = f"It got to {goal}, but not cleanly."  # the contact that failed it comes next
    elif data.get("entered_forbidden"):
        verdict = f"It went through the red zone ({', '.join(data['entered_forbidden'])})."
    elif data["reached_distance"] < REACHED:  # there, but the task's own test failed (a stir, a grasp)
        verdict = f"It got to {goal}, but did not do the task as taught."
    else:
        verdict = f"It missed {goal} by {100 * data['reached_distance']:.1f} cm."
    number = f"Try {int(data['id']) + 1}: " if isinstance(data.get("id"), int) else ""
    text = f"{number}**{verdict}**{touched_words(touched)}"
    if data.get("imitator"):
        who = label_of(IMITATOR_LABELS, data["imitator"])
        costs = ", ".join(f"{frame_words(f)} {h:.2f}" for f, h in data["H_per_frame"].items())
        text = (
            f"**{who} imitated the teacher** ({label_of(IMITATOR_LABELS, teacher)}); its "
            f"hand path is drawn. {text} How far it is from each view (0 = as taught): {costs}. "
            "**New start** or **Record** brings the teacher back."
        )
    if not data["success"] and not data.get("out_of_reach"):
        text += " Press **Let it practise** (Practise tab)."
    return text


def played_words(played: str | None, method: str, alphas: Mapping[str, float] | None) -> str:
    """Which model a reproduction played: the practised motion (``played`` "practised: <method>, job
    <id>", :func:`studio.session.practice.playing`), else the taught model, with its weights when
    ``method`` weighs the views by them (3.29)."""
    if played and played != TAUGHT:
        how, _, job = played.removeprefix("practised: ").partition(", job ")
        practice = label_of(RELEARNING_LABELS, how) if how in RELEARNING_LABELS.values() else how
        return (
            f"It played **the practised motion** ({practice}, job {job}), which the weights do not change; "
            "it plays until the table, the start or the teaching changes."
        )
    if method in ALPHA_METHODS and alphas:
        weights = ", ".join(f"{frame_words(f)} {a:.0%}" for f, a in alphas.items())
        return f"It played **the taught model**, weighted {weights}."
    return "It played **the taught model**; this method ignores the weights."


STOPPED = {
    "converged": ", then it stopped improving",
    "budget": ", all it was given",
    "reward threshold": ", then it was good enough",
}
"""Why a finished practice stopped, after its count of trials (4.5.5, 4.7)."""


def practice_words(job: dict[str, Any]) -> str:
    """What a finished practice (relearning job, chapter 4) did, in plain words."""
    if job["status"] == "failed":
        return f"**{plain_error(job.get('error'))}**"
    count = plural(len(job["trials"]), "trial")
    first = next((t["index"] for t in job["trials"] if t["success"]), None)
    if job["status"] == "cancelled":
        head = f"Practice cancelled after {count}."
    elif job["status"] == "interrupted":
        head = f"Practice interrupted after {count}."
    else:
        head = f"Practice done: {count}{STOPPED.get(job.get('reason'), '')}."
    if first == 0 and len(job["trials"]) == 1:
        return (
            "**It already works from here**: the first try, without practice, reached the goal. Put an "
            "obstacle in its way (**Table** tab) and practise again."
        )
    if first is not None:
        return f"{head} **It succeeded** first at trial {first + 1}; the robot now plays its best trial."
    if job["best_trial"] is not None:
        return f"{head} It did not succeed yet; the robot plays its best try. Try more trials."
    return f"{head} It did not succeed yet."


REASONS = {
    "reach": "the arm cannot reach that far",
    "joint limit": "the {detail} is at the end of its range",
    "contact": "the hand or arm is touching the {detail}",
}
"""Why the hand stopped short of where it was pulled (studio.sim.drag.why_short), in plain words."""


def follow_words(follow: Any) -> str:
    """A sentence when the hand rests short of the drag target (a :class:`studio.sim.drag.Follow`), else
    an empty string: the ball went back to the hand, and this says why."""
    if follow.reason is None:
        return ""
    detail = ", the ".join(part_words(d) for d in follow.detail) or "table"
    reason = REASONS[follow.reason].format(detail=detail)
    return (
        f"**The hand stopped {100 * follow.gap:.0f} cm short of where you pulled it: {reason}.** The white "
        "ball shows where the hand is; drag it again from there."
    )


def compare_sentence(label: str, job: dict[str, Any]) -> str:
    """One finished practice of a comparison in one sentence: when it first succeeded and its best reward."""
    trials = job.get("trials") or []
    if job.get("status") == "failed" or not trials:
        return f"**{label}**: {plain_error(job.get('error'))}"
    first = next((t["index"] for t in trials if t["success"]), None)
    best = max(t["reward"] for t in trials)
    when = f"succeeded first at trial {first + 1}" if first is not None else "did not succeed"
    return f"**{label}**: {when} in {plural(len(trials), 'trial')}; best reward {best:.1f}."
