"""The demonstrations as a visible list: each row in its path's colour, with its verdict and a Delete button;
after a deletion, an Undo button brings the last deleted demonstration back (with its number and colour).

The list is rebuilt from the session whenever a demonstration is recorded, deleted or restored; the verdict
is :func:`studio.ui.verdict.judge`'s (the session's own when it gives one).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from studio.demos.demonstration import Demonstration
from studio.ui.overlays import demo_colour, hex_colour
from studio.ui.verdict import Verdict

MARKS = {True: "✔", False: "✘", None: "·"}


def row_html(index: int, verdict: Verdict) -> str:
    """One row: a swatch of the demonstration's colour, its number, a mark and the verdict's words."""
    colour = hex_colour(demo_colour(index))
    tone = {True: "#2b8a3e", False: "#c92a2a", None: "#666"}[verdict.success]
    return (
        f'<div style="display:flex;align-items:center;gap:6px;font-size:0.85em">'
        f'<span style="display:inline-block;width:14px;height:14px;border-radius:3px;background:{colour}">'
        f"</span><b>#{index}</b>"
        f'<span style="color:{tone}">{MARKS[verdict.success]} {verdict.words}</span></div>'
    )


class DemoList:
    """The rows of one browser's demonstration list, under ``gui``'s current container.

    Parameters
    ----------
    gui : viser.GuiApi
    folder : viser.GuiFolderHandle
        The container the rows are put in.
    delete : callable or None
        ``delete(index)``, called by a row's Delete button (None: a watcher's list, without buttons).
    keep : callable or None
        ``keep(index, keep)``: keep a demonstration that missed for training (True), or follow its check
        again (None).
    restore : callable or None
        ``restore(index)``: undo the deletion of demonstration ``index`` (the session keeps the last ones).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        folder: Any,
        delete: Callable[[int], None] | None,
        keep: Callable[[int, bool | None], None] | None = None,
        restore: Callable[[int], None] | None = None,
    ) -> None:
        self.gui, self.folder, self.delete, self.keep, self.restore = gui, folder, delete, keep, restore
        self.rows: list[Any] = []
        with folder:
            self.empty = gui.add_markdown("No demonstrations yet.")

    def show(self, demos: list[tuple[int, Demonstration, Verdict]], undo: int | None = None) -> None:
        """Replace the rows by one per demonstration ``(index, demonstration, verdict)``, after an Undo
        button for ``undo``, the last deleted demonstration (None: nothing to undo)."""
        for handle in self.rows:
            handle.remove()
        self.rows = []
        self.empty.visible = not demos
        with self.folder:
            if self.restore is not None and undo is not None:
                button = self.gui.add_button(
                    f"Undo delete #{undo}", icon=viser.Icon.ARROW_BACK_UP, hint="Bring it back, as it was"
                )
                button.on_click(lambda _, k=undo: self.restore(k))  # type: ignore[misc]
                self.rows.append(button)
            for index, _, verdict in demos:
                self.rows.append(self.gui.add_html(row_html(index, verdict)))
                if self.delete is not None:
                    button = self.gui.add_button(f"Delete #{index}", color="gray", hint="Remove it for good")
                    button.on_click(lambda _, k=index: self.delete(k))  # type: ignore[misc]
                    self.rows.append(button)
                if self.keep is not None and verdict.success is False and verdict.used is not None:
                    kept = verdict.kept is True
                    label = f"Leave #{index} out" if kept else f"Keep #{index} anyway"
                    toggle = self.gui.add_button(label, color="gray", hint="Whether it trains the model")
                    toggle.on_click(lambda _, k=index, v=None if kept else True: self.keep(k, v))  # type: ignore[misc]
                    self.rows.append(toggle)
