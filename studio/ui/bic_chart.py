"""The Learn tab's model-selection chart: per frame, the BIC of each K tried (3.21, with the effective
sample count of :mod:`studio.learn.selection`) and the K chosen at its minimum.

Each frame's curve is drawn relative to its own minimum (BIC - min BIC), so frames of different scales
share one axis and every curve touches 0 at the K chosen.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import viser

TITLE = "Model detail chosen by BIC"
LABELS = {"joints": "posture", "hand": "hand path"}
"""The frames in the Learn tab's words (the others: "hand to <object>")."""
COLOURS = ("#1f77b4", "#e6781e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


def frame_label(frame: str) -> str:
    """A frame's short name for the chart's legend."""
    return LABELS.get(frame, f"hand to {frame.removeprefix('object:')}")


def add_bic_chart(gui: viser.GuiApi) -> viser.GuiUplotHandle:
    """An empty, hidden chart; :func:`show_bic` fills it after Teach."""
    return gui.add_uplot(
        data=(np.zeros(1), np.zeros(1)),
        series=({"label": "K"}, {"label": "BIC"}),
        title=TITLE,
        scales={"x": {"time": False}},
        aspect=1.6,
        visible=False,
    )


def bic_series(curves: Mapping[str, Mapping[str, Any]]) -> tuple[tuple[np.ndarray, ...], tuple, str]:
    """(data, series, title) of the chart: x = K, one line per frame of BIC - its minimum (NaN where that
    K was not tried), the title naming each frame's K."""
    ks = np.arange(1, max(max(c["k"]) for c in curves.values()) + 1, dtype=float)
    data, series, chosen = [ks], [{"label": "K"}], []
    for (frame, curve), colour in zip(curves.items(), COLOURS * len(curves), strict=False):
        line = np.full(ks.size, np.nan)
        bic = np.asarray(curve["bic"], float)
        line[np.asarray(curve["k"], int) - 1] = bic - bic.min()
        data.append(line)
        series.append({"label": frame_label(frame), "stroke": colour, "width": 2})
        chosen.append(f"{frame_label(frame)} {curve['chosen']}")
    return tuple(data), tuple(series), f"{TITLE} (BIC - its minimum): K = " + ", ".join(chosen)


def show_bic(chart: viser.GuiUplotHandle, info: Mapping[str, Any] | None) -> None:
    """Draw the model's BIC curves (``info["bic_curve"]``), or hide the chart where no K was chosen."""
    curves = {f: c for f, c in ((info or {}).get("bic_curve") or {}).items() if len(c["k"]) > 1}
    if not curves:
        chart.visible = False
        return
    data, series, title = bic_series(curves)
    chart.series, chart.title = series, title
    chart.data = data
    chart.visible = True
