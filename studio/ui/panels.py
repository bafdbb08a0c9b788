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

ROBOT_LABELS = {"HOAP-3": "hoap3", "HOAP-2": "hoap2", "Robota II": "robota2"}
IMITATOR_LABELS = {"same as the teacher": None, **ROBOT_LABELS}
"""The robot that reproduces (3.4.1): the demonstrator, or another robot the task is retargeted to."""
TASK_LABELS = {"Put the hand in the box": "box", "Free (no task)": None}
PLACE_LABELS = {
    "nothing (move the view)": None,
    "box": "box",
    "obstacle": "obstacle",
    "target dot": "dot",
    "forbidden volume": "forbidden",
}
RELEARNING_LABELS = {"Taguchi": "taguchi", "NAC": "nac", "CMA-ES": "cmaes"}
METHOD_LABELS = {
    "dynamical system (learns by practice)": "ds",
    "potential field (goes around obstacles)": "potential-field",
    "learned dynamical system": "learned-ds",
    "gamma-IK": "gamma-ik",
    "constraint-based IK": "constraint-ik",
}
COMPONENT_OPTIONS = ("auto", *(str(k) for k in range(1, 11)))
FRAME_LABELS = {
    "joints": "the arm's posture",
    "hand": "the hand's path",
}
ALPHA_LABELS = ("Weight: posture", "Weight: hand path", "Weight: hand to objects")
HINT = (
    "**Grab the robot's hand** (the big arrows at its hand) **and show it how to put its hand into the "
    "box.** Each drag is one demonstration. Do it 4-6 times: press **New start**, then drag the hand into "
    "the box."
)
PRACTICE_BUDGET = 200
"""Default number of practice trials: enough for the reward curve to show the rise (chapter 4)."""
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

    tabs: Any
    session_info: viser.GuiMarkdownHandle
    status: viser.GuiMarkdownHandle
    curve: viser.GuiUplotHandle
    progress: viser.GuiProgressBarHandle
    compare_curve: viser.GuiUplotHandle
    expert: viser.GuiMarkdownHandle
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


def build_panels(gui: viser.GuiApi, joint_names: tuple[str, ...], lower: np.ndarray, upper: np.ndarray,
                 q: np.ndarray, watch: bool) -> Panels:  # fmt: skip
    """Create the control panel; ``watch`` gives a read-only panel (no controls)."""
    c: dict[str, Any] = {}
    session_info = gui.add_markdown("")
    status = gui.add_markdown(HINT if not watch else "")
    tabs = gui.add_tab_group()
    if not watch:
        with tabs.add_tab("Teach", icon=viser.Icon.HAND_GRAB):
            c["auto_record"] = gui.add_checkbox(
                "Record each drag", True, hint="Grabbing the hand starts a demonstration, letting go ends it."
            )
            c["record"] = gui.add_button(
                "Record", icon=viser.Icon.PLAYER_RECORD, hint="Start a demonstration"
            )
            c["stop"] = gui.add_button("Stop", disabled=True, hint="End the demonstration and keep it")
            c["new_start"] = gui.add_button(
                "New start",
                icon=viser.Icon.ARROW_BACK_UP,
                hint="Moves the arm to another start posture near rest (nothing is recorded)",
            )
            c["auto"] = gui.add_button(
                "Show me (auto-demonstrate)", hint="A scripted teacher records 4 demonstrations (4.6)"
            )
            c["hand"] = gui.add_button("Open / close the hand", hint="The gripper command h in {0, 1}")
            c["demo"] = gui.add_dropdown("Demonstration", ("none",), hint="Recorded demonstrations")
            c["delete_demo"] = gui.add_button("Delete demonstration", color="red")
            with gui.add_folder("Joint sliders", expand_by_default=False):
                c["joints"] = [
                    gui.add_slider(
                        joint_label(name),
                        min=float(np.ceil(lo * DEG)),
                        max=float(np.floor(hi * DEG)),
                        step=0.5,
                        initial_value=round(
                            float(np.clip(v * DEG, np.ceil(lo * DEG), np.floor(hi * DEG))), 1
                        ),
                        hint="Moves the hand to where this posture puts it (keyboard: arrows)",
                    )  # fmt: skip
                    for name, lo, hi, v in zip(joint_names, lower, upper, q, strict=True)
                ]
            with gui.add_folder("Robot and task", expand_by_default=False):
                c["robot"] = gui.add_dropdown("Robot", tuple(ROBOT_LABELS))
                c["arm"] = gui.add_dropdown("Arm", ("right", "left"))
                c["task"] = gui.add_dropdown("Task", tuple(TASK_LABELS))
                c["imitator"] = gui.add_dropdown(
                    "Imitator robot", tuple(IMITATOR_LABELS),
                    hint="Teach on one robot, let another reproduce (Try it): the posture is mapped to its "
                    "joints and the hand path rescaled to its reach (3.4.1)",
                )  # fmt: skip
        with tabs.add_tab("Scene", icon=viser.Icon.BOX):
            gui.add_markdown("Choose what to place, then click the table. Drag the arrows to move an object.")
            c["place"] = gui.add_dropdown("Place on click", tuple(PLACE_LABELS))
            c["object"] = gui.add_dropdown("Object", ("box",))
            c["size"] = gui.add_vector3("Size [m]", (0.12, 0.12, 0.03), min=(0.01,) * 3, max=(0.29,) * 3,
                                        step=0.01)  # fmt: skip
            c["delete_object"] = gui.add_button("Delete object", color="red")
        with tabs.add_tab("Learn", icon=viser.Icon.SCHOOL):
            c["components"] = gui.add_dropdown(
                "Gaussians (K)", COMPONENT_OPTIONS, hint="Components of each GMM; auto picks K by BIC"
            )
            c["use_joints"] = gui.add_checkbox("Use the posture", True, hint="Frame: joint angles")
            c["use_hand"] = gui.add_checkbox("Use the hand path", True, hint="Frame: hand position")
            c["use_objects"] = gui.add_checkbox(
                "Use the objects", True, hint="Frames: hand relative to objects"
            )
            c["alphas"] = [
                gui.add_slider(label, min=0.0, max=1.0, step=0.01, initial_value=round(1 / 3, 2),
                               hint=f"alpha_{k + 1} of the cost H (3.29); the three stay normalised")
                for k, label in enumerate(ALPHA_LABELS)
            ]  # fmt: skip
            c["train"] = gui.add_button("Teach", icon=viser.Icon.BULB, hint="Fit GMMs and GMR (3.18-3.24)")
            c["learned"] = gui.add_markdown("")
            c["method"] = gui.add_dropdown("Method", tuple(METHOD_LABELS))
            c["try"] = gui.add_button(
                "Try it",
                icon=viser.Icon.PLAYER_PLAY,
                hint="Reproduce from where you put the arm (New start, sliders), else from where the "
                "demonstrations started",
            )
            c["result"] = gui.add_markdown("")
        with tabs.add_tab("Practise", icon=viser.Icon.REPEAT):
            c["relearn_method"] = gui.add_dropdown(
                "Practice method",
                tuple(RELEARNING_LABELS),
                hint="Taguchi: orthogonal arrays (4.7); NAC: eNAC (4.5)",
            )
            c["budget"] = gui.add_number(
                "Trials", PRACTICE_BUDGET, min=1, max=1000, step=1, hint="Budget of rollouts"
            )
            c["seed"] = gui.add_number("Seed", 0, min=0, max=1_000_000, step=1)
            c["relearn"] = gui.add_button("Let it practise", icon=viser.Icon.REPEAT, color="orange")
            c["cancel"] = gui.add_button("Cancel", disabled=True)
            c["compare"] = gui.add_button("Compare methods", hint="NAC, Taguchi and CMA-ES on the same setup")
        with tabs.add_tab("Session", icon=viser.Icon.DEVICE_FLOPPY):
            gui.add_markdown("Everything is saved as it happens.")
            c["export"] = gui.add_button("Export session", icon=viser.Icon.DOWNLOAD)
            c["import"] = gui.add_upload_button(
                "Import session", icon=viser.Icon.UPLOAD, mime_type=".zip,*/*"
            )
            c["rerun"] = gui.add_button("Download Rerun recording", icon=viser.Icon.DOWNLOAD)
    progress = gui.add_progress_bar(0.0, visible=False)
    curve = _curve(gui, "Reward per trial", ("reward", "best so far"))
    curve.visible = False  # shown when a practice starts
    compare_curve = _curve(gui, "Compare methods", tuple(RELEARNING_LABELS))
    compare_curve.visible = False
    with gui.add_folder("Expert", expand_by_default=False):
        gui.add_markdown(EXPERT)
        expert = gui.add_markdown("")
    return Panels(tabs, session_info, status, curve, progress, compare_curve, expert, c)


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
