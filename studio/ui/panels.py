"""The studio's control panel for one browser, laid out by the steps of the first five minutes (ux.md).

:func:`build_panels` only creates the GUI elements and returns their handles; ``studio.ui.studio`` wires
them to the session. Plain words first; the thesis's words (alpha weights, GMR, eNAC, Taguchi, orthogonal
array) are in the tooltips and in the Expert folder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser

from studio.tasks.lessons import LESSONS
from studio.ui.bic_chart import add_bic_chart
from studio.ui.overlays import legend_html

ROBOT_LABELS = {"HOAP-3": "hoap3", "HOAP-2": "hoap2", "Robota II": "robota2"}
IMITATOR_LABELS = {"same as the teacher": None, **ROBOT_LABELS}
"""The robot that reproduces (3.4.1): the demonstrator, or another robot the task is retargeted to."""
TASK_LABELS = {**{lesson.title: task for task, lesson in LESSONS.items()}, "Free (no task)": None}
"""The six thesis tasks by their lessons' titles (appendix A, 4.6), and the free table."""
VARIANT_WORDS = {"contralateral": "across the body", "ipsilateral": "on the hand's own side"}
"""A task variant in plain words (stirring's locations are shown as "place A"...)."""
PLACE_LABELS = {
    "nothing (move the view)": None,
    "box": "box",
    "obstacle": "obstacle",
    "target dot": "dot",
    "forbidden volume": "forbidden",
}
RELEARNING_LABELS = {"Taguchi": "taguchi", "NAC": "nac", "CMA-ES": "cmaes"}
METHOD_LABELS = {
    "blends posture and hand path": "gamma-ik",
    "keeps what the demonstrations agree on": "constraint-ik",
    "pulled to the box (learns by practice)": "ds",
    "goes around obstacles": "potential-field",
    "learned motion": "learned-ds",
}
"""Try it's methods in plain words, the default first: it weighs the views by the weight sliders (3.29)."""
METHOD_HINT = (
    "Thesis words: pulled to the box = dynamical system (4.3); goes around obstacles = potential field "
    "(5.1); learned motion = learned dynamical system (5.2); blends posture and hand path = gamma-IK "
    "(3.33-3.40); keeps what the demonstrations agree on = constraint-based IK (3.47)"
)
COMPONENT_OPTIONS = ("auto", *(str(k) for k in range(1, 11)))
FRAME_LABELS = {
    "joints": "the arm's posture",
    "hand": "the hand's path",
}
ALPHA_LABELS = ("Weight: posture", "Weight: hand path", "Weight: hand to objects")
HINT = (
    "**Grab the robot's hand** (the white ball on it) **and drag it into the box.** It moves in the plane "
    "facing you; drop it on the box and it goes over the opening. Each drag is one demonstration: do 4-6, "
    "pressing **New start** before each."
)
REWARD_WORDS = (
    "The reward of a trial is minus its cost: how far the hand ended from the box, how long and jerky the "
    "path was, and a large penalty for touching the obstacle. 0 would be perfect; about -20 is a good try, "
    "-300 far off or a collision. The gold line is the best so far."
)
PRACTICE_BUDGET = 200
"""Default number of practice trials: enough for the reward curve to show the rise (chapter 4)."""
TRIALS_DRAWN = 5
"""Practice trials drawn at once by default: the best and the latest."""
LAYER_LABELS = {
    "demonstrations": "Demonstrations",
    "model": "What it learned",
    "plan": "Plan, last try",
    "trials": "Practice trials",
}
EXPERT = """**Thesis words** (Guenter, EPFL 2009)

- *Frames*: the task is encoded in several reference frames: joint angles, hand position, hand relative
  to each object (3.1).
- *GMM / GMR*: each frame's demonstrations are encoded by a Gaussian mixture (K components, chosen by BIC
  when K is auto; the ellipses) and regressed over time (GMR, 3.19-3.24; the tube).
- *alpha weights*: the cost H (3.29) mixes the frames' costs with alpha_1..3; the learned weights (3.27)
  say how consistent each frame was across the demonstrations.
- *Relearning* (chapter 4): the reproduction is a dynamical system modulated by the GMR; *eNAC* (episodic
  Natural Actor-Critic, 4.5) follows the natural gradient of the reward; *Taguchi* (4.7) explores with an
  *orthogonal array* of parameter levels; CMA-ES adapts a search distribution.
"""
DEG = 180.0 / np.pi


@dataclass
class Panels:
    """Handles of one browser's controls (``None`` where a watcher has no control)."""

    session_info: viser.GuiMarkdownHandle
    status: viser.GuiMarkdownHandle
    note: viser.GuiMarkdownHandle
    curve: viser.GuiUplotHandle
    progress: viser.GuiProgressBarHandle
    compare_curve: viser.GuiUplotHandle
    compare_words: viser.GuiMarkdownHandle
    expert: viser.GuiMarkdownHandle
    demo_folder: Any
    controls: dict[str, Any] = field(default_factory=dict)
    hint: str = HINT


def _curve(gui: viser.GuiApi, title: str, series: tuple[str, ...]) -> viser.GuiUplotHandle:
    colours = ("#e6781e", "#1f77b4", "#2ca02c", "#d62728")
    return gui.add_uplot(
        data=tuple(np.zeros(1) for _ in range(len(series) + 1)),
        series=(
            {"label": "trial"},
            *({"label": s, "stroke": c, "width": 2} for s, c in zip(series, colours, strict=False)),
        ),
        title=title,
        scales={"x": {"time": False}},
        aspect=1.6,
    )


def _practice_charts(gui: viser.GuiApi) -> tuple[Any, ...]:
    progress = gui.add_progress_bar(0.0, visible=False)
    curve = _curve(gui, "Reward per trial", ("reward", "best so far"))
    curve.visible = False  # shown when a practice starts
    gui.add_markdown(REWARD_WORDS)
    compare_words = gui.add_markdown("")
    compare_curve = _curve(gui, "Compare methods", tuple(RELEARNING_LABELS))
    compare_curve.visible = False
    return progress, curve, compare_curve, compare_words


def _teach_tab(gui: viser.GuiApi, c: dict[str, Any], joints: tuple, q: np.ndarray) -> Any:
    c["auto_record"] = gui.add_checkbox(
        "Record each drag", True, hint="Grabbing the hand starts a demonstration, letting go ends it."
    )
    c["record"] = gui.add_button("Record", icon=viser.Icon.PLAYER_RECORD, hint="Start a demonstration")
    c["stop"] = gui.add_button("Stop", disabled=True, hint="End the demonstration and keep it")
    c["new_start"] = gui.add_button(
        "New start", icon=viser.Icon.ARROW_BACK_UP,
        hint="Moves the arm to another start posture near rest (nothing is recorded)",
    )  # fmt: skip
    c["auto"] = gui.add_button(
        "Show me (auto-demonstrate)", hint="A scripted teacher records 4 demonstrations (4.6)"
    )
    c["hand"] = gui.add_button("Open / close the hand", hint="The gripper command h in {0, 1}")
    demo_folder = gui.add_folder("Your demonstrations", expand_by_default=True)
    names, lower, upper = joints
    with gui.add_folder("Joint sliders", expand_by_default=False):
        c["joints"] = [
            gui.add_slider(
                joint_label(name),
                min=float(np.ceil(lo * DEG)),
                max=float(np.floor(hi * DEG)),
                step=0.5,
                initial_value=round(float(np.clip(v * DEG, np.ceil(lo * DEG), np.floor(hi * DEG))), 1),
                hint="Moves the hand to where this posture puts it (keyboard: arrows)",
            )  # fmt: skip
            for name, lo, hi, v in zip(names, lower, upper, q, strict=True)
        ]
    with gui.add_folder("Robot and task", expand_by_default=False):
        c["robot"] = gui.add_dropdown("Robot", tuple(ROBOT_LABELS))
        c["arm"] = gui.add_dropdown("Arm", ("right", "left"))
        c["task"] = gui.add_dropdown("Task", tuple(TASK_LABELS))
        c["variant"] = gui.add_dropdown("Where", ("-",), hint="The task's variant (appendix A)")
        c["imitator"] = gui.add_dropdown(
            "Imitator robot", tuple(IMITATOR_LABELS),
            hint="Teach on one robot, let another reproduce (Try it): the posture is mapped to its "
            "joints and the hand path rescaled to its reach (3.4.1)",
        )  # fmt: skip
    return demo_folder


def _learn_tab(gui: viser.GuiApi, c: dict[str, Any]) -> None:
    c["components"] = gui.add_dropdown(
        "Model detail", COMPONENT_OPTIONS,
        hint="Thesis words: the number K of Gaussians of each GMM (3.2); auto picks K by BIC (3.21)",
    )  # fmt: skip
    c["use_joints"] = gui.add_checkbox("Use the posture", True, hint="Frame: joint angles")
    c["use_hand"] = gui.add_checkbox("Use the hand path", True, hint="Frame: hand position")
    c["use_objects"] = gui.add_checkbox("Use the objects", True, hint="Frames: hand relative to objects")
    c["alphas"] = [
        gui.add_slider(label, min=0.0, max=1.0, step=0.01, initial_value=round(1 / 3, 2),
                       hint=f"alpha_{k + 1} of the cost H (3.29); the three stay normalised")
        for k, label in enumerate(ALPHA_LABELS)
    ]  # fmt: skip
    gui.add_markdown(
        "The weights act at once, without teaching again, on *blends posture and hand path* (the default) "
        "and *keeps what the demonstrations agree on*, which re-plan as you move them. *Pulled to the box*, "
        "*goes around obstacles*, *learned motion* and a practised motion ignore them."
    )
    c["train"] = gui.add_button("Teach", icon=viser.Icon.BULB, hint="Fit GMMs and GMR (3.18-3.24)")
    c["learned"] = gui.add_markdown("")
    c["bic"] = add_bic_chart(gui)
    c["method"] = gui.add_dropdown("Method", tuple(METHOD_LABELS), hint=METHOD_HINT)
    c["try"] = gui.add_button(
        "Try it", icon=viser.Icon.PLAYER_PLAY,
        hint="Reproduce from where you put the arm (New start, sliders), else from where the "
        "demonstrations started",
    )  # fmt: skip
    c["result"] = gui.add_markdown("")


def _practise_tab(gui: viser.GuiApi, c: dict[str, Any]) -> tuple[Any, ...]:
    c["relearn_method"] = gui.add_dropdown(
        "Practice method", tuple(RELEARNING_LABELS),
        hint="Thesis words: Taguchi = orthogonal arrays (4.7); NAC = episodic Natural Actor-Critic (4.5)",
    )  # fmt: skip
    c["budget"] = gui.add_number(
        "Trials", PRACTICE_BUDGET, min=1, max=1000, step=1, hint="Budget of rollouts"
    )
    c["seed"] = gui.add_number("Seed", 0, min=0, max=1_000_000, step=1)
    c["relearn"] = gui.add_button("Let it practise", icon=viser.Icon.REPEAT, color="orange")
    c["cancel"] = gui.add_button("Cancel", disabled=True)
    c["compare"] = gui.add_button("Compare methods", hint="NAC, Taguchi and CMA-ES on the same setup")
    return _practice_charts(gui)


def _view_folder(gui: viser.GuiApi, c: dict[str, Any]) -> None:
    with gui.add_folder("View", expand_by_default=True):
        c["camera"] = gui.add_button_group("Camera", ("Reset", "Front", "Side", "Top"))
        for layer, words in LAYER_LABELS.items():
            c[f"layer:{layer}"] = gui.add_checkbox(words, True, hint=f"Show or hide the {layer} layer")
        c["trials_drawn"] = gui.add_number(
            "Trials drawn", TRIALS_DRAWN, min=1, max=100, step=1,
            hint="Practice trials drawn at once: the best and the latest ones",
        )  # fmt: skip
        c["legend"] = gui.add_html(legend_html())


def build_panels(gui: viser.GuiApi, joint_names: tuple[str, ...], lower: np.ndarray, upper: np.ndarray,
                 q: np.ndarray, watch: bool) -> Panels:  # fmt: skip
    """Create the control panel; ``watch`` gives a read-only panel (the view's controls, no others)."""
    c: dict[str, Any] = {}
    session_info = gui.add_markdown("")
    status = gui.add_markdown(HINT if not watch else "")
    note = gui.add_markdown("")  # why the hand stopped short of where it was pulled
    demo_folder = None
    if watch:
        demo_folder = gui.add_folder("Demonstrations", expand_by_default=True)
        progress, curve, compare_curve, compare_words = _practice_charts(gui)
    else:
        tabs = gui.add_tab_group()
        with tabs.add_tab("Show"):
            demo_folder = _teach_tab(gui, c, (joint_names, lower, upper), q)
        with tabs.add_tab("Table"):
            gui.add_markdown("Choose what to place, then click the table. Drag an object to move it.")
            c["place"] = gui.add_dropdown("Place on click", tuple(PLACE_LABELS))
            c["object"] = gui.add_dropdown("Object", ("box",))
            c["size"] = gui.add_vector3("Size [m]", (0.12, 0.12, 0.03), min=(0.01,) * 3, max=(0.29,) * 3,
                                        step=0.01)  # fmt: skip
            c["delete_object"] = gui.add_button("Delete object", color="red")
        with tabs.add_tab("Learn"):
            _learn_tab(gui, c)
        with tabs.add_tab("Practise"):
            progress, curve, compare_curve, compare_words = _practise_tab(gui, c)
        with tabs.add_tab("Save"):
            gui.add_markdown("Everything is saved as it happens.")
            c["export"] = gui.add_button("Export session", icon=viser.Icon.DOWNLOAD)
            c["import"] = gui.add_upload_button(
                "Import session", icon=viser.Icon.UPLOAD, mime_type=".zip,*/*"
            )
            c["rerun"] = gui.add_button("Download Rerun recording", icon=viser.Icon.DOWNLOAD)
    _view_folder(gui, c)
    with gui.add_folder("Expert", expand_by_default=False):
        gui.add_markdown(EXPERT)
        expert = gui.add_markdown("")
    charts = (curve, progress, compare_curve, compare_words)
    return Panels(session_info, status, note, *charts, expert, demo_folder, c)


def normalised(values: list[float], changed: int, value: float) -> list[float]:
    """The three alpha weights after one is set to ``value``: the other two keep their ratio and the sum
    stays 1 (3.29)."""
    value = float(np.clip(value, 0.0, 1.0))
    others = [k for k in range(len(values)) if k != changed]
    rest = sum(values[k] for k in others)
    out = list(values)
    out[changed] = value
    for k in others:
        out[k] = (1.0 - value) * (values[k] / rest if rest > 1e-9 else 1.0 / len(others))
    return out


def joint_label(name: str) -> str:
    """A joint slider's label in plain words: ``r_shoulder_pitch`` -> ``shoulder pitch [deg]``."""
    return f"{name.removeprefix('r_').removeprefix('l_').replace('_', ' ')} [deg]"


def plural(count: int, noun: str) -> str:
    """``1 trial``, ``2 trials``."""
    return f"{count} {noun}{'' if count == 1 else 's'}"


def relative_weights(weights: dict[str, float]) -> dict[str, float]:
    """The learned frame weights (3.27) as relative importance that sums to 1."""
    total = sum(weights.values())
    return {f: (w / total if total > 0 else 1.0 / len(weights)) for f, w in weights.items()}


def frame_words(frame: str) -> str:
    """A frame's name in plain words."""
    return FRAME_LABELS.get(frame, f"the hand relative to the {frame.removeprefix('object:')}")
