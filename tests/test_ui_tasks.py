"""The six thesis tasks in the studio's panel (fake browser): each is offered by its lesson's title, brings
its scene and its lesson's words, a variant is chosen in the panel, and a non-box task goes through
Show me -> Teach -> Try it with words about its goal, not the box."""

from __future__ import annotations

import re
from pathlib import Path

from test_ui_studio import manager, open_browser, session_of, status_text, studio, wait_for  # noqa: F401
from ui_client import FakeBrowser

from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.tasks.lessons import LESSONS
from studio.ui import panels
from studio.ui.panels import TASK_LABELS
from studio.ui.studio import StudioUI
from studio.ui.wording import plain_error, practice_words, result_words, task_hint, variant_words


def rebuilt(ui: StudioUI, session: Session, browser: FakeBrowser, label: str, value: str) -> None:
    """Set the dropdown ``label`` to ``value`` and wait for the view rebuilt for the new choice and wired
    (attached to the session's live worker): a change sent before then would be lost."""
    old = ui.lives[session.id].views[0]
    browser.set_gui_value(label, value)
    wait_for(lambda: ui.lives[session.id].views and ui.lives[session.id].views[0] is not old, timeout=90.0)
    labels = ("Record", "Show me (auto-demonstrate)", "Task", "Where", "Teach", "Try it")
    browser.wait_until(
        lambda: all(sum(e.get("label") == k for e in browser.gui.values()) == 1 for k in labels), timeout=60.0
    )


def test_the_panel_offers_the_six_tasks_with_their_scenes_words_and_variants(studio: StudioUI) -> None:  # noqa: F811
    assert set(TASK_LABELS.values()) == {*LESSONS, None}
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        for task, lesson in LESSONS.items():
            if session.task != task:
                rebuilt(studio, session, browser, "Task", lesson.title)
            assert session.task == task
            wanted = {o.name for o in lesson.scene(session.robot, session.arm, session.variant)}
            assert {o.name for o in session.scene} <= wanted  # the task's table (the box without obstacle)
            hint = task_hint(task)  # the box keeps its drag instructions; the others say the lesson's words
            assert task == "box" or lesson.teach in hint
            browser.wait_until(lambda hint=hint: hint in status_text(browser), timeout=30.0)
            detail = browser.gui[browser.gui_uuid("Model detail")]
            assert detail["value"] == str(lesson.components), task  # the K that suits the task
            variant = browser.gui[browser.gui_uuid("Where")]
            assert variant.get("visible", True) is bool(lesson.variants), task
            if lesson.variants:
                assert session.variant == lesson.variants[0]
                last = lesson.variants[-1]
                rebuilt(studio, session, browser, "Where", variant_words(last))
                assert (session.task, session.variant) == (task, last)


def test_a_non_box_task_shows_teaches_and_tries_with_words_about_its_goal(studio: StudioUI) -> None:  # noqa: F811
    with open_browser(studio) as browser:
        session = session_of(studio, browser)
        rebuilt(studio, session, browser, "Task", LESSONS["dots"].title)
        assert session.task == "dots"
        browser.click_button("Show me (auto-demonstrate)")
        wait_for(lambda: len(session.demonstrations) == 4, timeout=120.0)
        browser.click_button("Teach")
        wait_for(lambda: session.model is not None, timeout=120.0)
        browser.click_button("Try it")
        wait_for(lambda: len(session.reproductions) == 1, timeout=120.0)
        browser.wait_until(lambda: "Try 1:" in status_text(browser), timeout=30.0)
        words = status_text(browser)
        assert "box" not in words, words
        assert "It worked." in words or "the goal" in words, words


def test_a_new_task_judges_the_demonstrations_by_its_own_success_test(manager: SessionManager) -> None:  # noqa: F811
    session = manager.create(task="box")
    session.auto_demonstrate(2, seed=1)
    session.keep_demonstration(1, True)
    assert all(c["reached"] for c in session.checks.values())
    session.configure(task="stirring")  # the box's demonstrations do not stir the saucepan
    assert [c["reached"] for c in session.checks.values()] == [False, False]
    assert [c["keep"] for c in session.checks.values()] == [None, None]  # the keep was for the box
    assert sorted(session.demonstrations) == [0, 1]  # kept in the list, left out of training
    session.configure(task="box")
    assert all(c["reached"] for c in session.checks.values())


def test_the_words_name_the_tabs_the_panel_has() -> None:
    """A first-try success sends the learner to the tab where the obstacle is placed, by its name."""
    tabs = re.findall(r"add_tab\(\"(\w+)\"\)", Path(panels.__file__).read_text())
    words = practice_words({"status": "done", "trials": [{"index": 0, "success": True}], "reason": None})
    assert "Table" in tabs and "**Table** tab" in words and "(Scene)" not in words


def test_a_failed_try_that_got_there_is_not_said_to_have_missed() -> None:
    """Stirring failed by its own test 4 mm from the goal: not "It missed the goal by 0.4 cm"."""
    data = {"id": 3, "success": False, "reached_distance": 0.004, "collided_with": [], "H_per_frame": {}}
    words = result_words(data, "hoap3", "the goal")
    assert "missed" not in words and "did not do the task as taught" in words
    words = result_words({**data, "entered_forbidden": ["V_left"]}, "hoap3", "the goal")
    assert "red zone (V_left)" in words
    error = "ModelError: model: the task model lacks frame(s) ['object:box']; fit it with frames [...]"
    assert "ModelError" not in plain_error(error) and "box" in plain_error(error)
