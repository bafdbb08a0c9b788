"""What the studio draws around the robot, in layers that can be hidden, and its legend.

Layers (:data:`LAYERS`): the demonstrations as hand paths, each in the colour of its number (it keeps it when
others are deleted); the model, the GMM as ellipsoids (2.3) and the GMR mean as a tube (2.4); the plan, the
live plan while an object moves and the last reproduction (green when it reached the goal, red when not);
the practice trials, faded, the best one bright. Table objects are drawn apart from their collision geometry:
a box as its floor and four walls (open, so "into the box" can be seen), an obstacle in one warning colour.
Each ``draw_*`` helper owns one node and replaces everything under it when called again.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import viser
import viser.transforms as vtf

from studio.ui.render import tube_mesh

Target = viser.ViserServer | viser.ClientHandle

PALETTE: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180), (23, 190, 207), (140, 86, 75), (148, 103, 189), (127, 127, 127), (57, 59, 121),
    (0, 110, 110),
)  # fmt: skip
"""Colours of demonstrations #0, #1, ...: matplotlib's tab10 without the hues of the plan, a success, a
failure, the trials and the obstacle (orange, green, red, olive, pink), a navy and a dark teal instead."""
PLAN_COLOUR = (230, 120, 30)
"""The live plan (orange)."""
SUCCESS_COLOUR, FAILURE_COLOUR = (40, 170, 60), (210, 40, 40)
"""A reproduction that reached the goal (green), and one that did not (red)."""
TRIAL_COLOUR = (200, 160, 0)
"""Practice trials (gold: faded, the best bright)."""
MODEL_COLOUR = (90, 160, 230)
"""The learned model (light blue ellipsoids, a navy tube)."""
HANDLE_COLOUR = (255, 255, 255)
"""The ball on the hand."""
WARNING_COLOUR = (250, 60, 140)
"""The obstacle: one warning colour (magenta), that no robot part, path or result uses."""
OBJECT_COLOURS: Mapping[str, tuple[tuple[int, int, int], float | None]] = {
    "box": ((184, 133, 77), None),
    "obstacle": (WARNING_COLOUR, 0.9),
    "dot": ((217, 38, 38), 0.9),
    "forbidden": ((230, 51, 51), 0.25),
}
"""RGB and opacity of each kind of table object (studio.sim.scene.KINDS)."""
VISUAL_WALL = 0.006
"""Drawn thickness of a box's floor and walls [m] (thicker than the collision walls, to be seen)."""
LAYERS: dict[str, str] = {
    "demonstrations": "/demonstrations",
    "model": "/model",
    "plan": "/plan",
    "trials": "/trials",
}
"""The layers that can be hidden, and their root nodes."""

ObjectNodes = tuple[viser.FrameHandle, list[viser.BoxHandle]]
"""An object's frame (at its centre) and the parts drawn under it."""


def hex_colour(rgb: Sequence[int]) -> str:
    return "#" + "".join(f"{int(c):02x}" for c in rgb)


def demo_colour(index: int) -> tuple[int, int, int]:
    """The colour of demonstration ``index`` (it stays with the demonstration)."""
    return PALETTE[index % len(PALETTE)]


def legend_html() -> str:
    """The legend of the 3-D view: a coloured swatch per meaning."""
    rows = (
        ("linear-gradient(90deg,#1f77b4,#17becf,#8c564b)", "your demonstrations (one colour each)"),
        (hex_colour(MODEL_COLOUR), "what it learned: ellipses where they agree, tube the mean path"),
        (hex_colour(PLAN_COLOUR), "the path it plans now (while you move an object)"),
        (hex_colour(SUCCESS_COLOUR), "its last try reached the box"),
        (hex_colour(FAILURE_COLOUR), "its last try missed"),
        (hex_colour(TRIAL_COLOUR), "practice trials (faded; the best bright)"),
        (hex_colour(WARNING_COLOUR), "obstacle"),
    )
    items = "".join(
        f'<div style="display:flex;align-items:center;gap:6px;margin:2px 0">'
        f'<span style="display:inline-block;width:14px;height:14px;border-radius:3px;background:{c}"></span>'
        f"<span>{words}</span></div>"
        for c, words in rows
    )
    return f'<div style="font-size:0.8em">{items}</div>'


def add_layers(target: Target) -> dict[str, viser.FrameHandle]:
    """The root frame of every layer (hide one with ``frame.visible = False``)."""
    return {name: target.scene.add_frame(root, show_axes=False) for name, root in LAYERS.items()}


def _fresh_root(target: Target, root: str) -> viser.FrameHandle:
    target.scene.remove_by_name(root)
    return target.scene.add_frame(root, show_axes=False)


def _segments(path: npt.ArrayLike) -> np.ndarray:
    path = np.asarray(path, dtype=np.float32)
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2:
        raise ValueError(f"path: shape {path.shape}, expected (T, 3) with T >= 2")
    return np.stack([path[:-1], path[1:]], axis=1)


def fade(color: Sequence[int], amount: float, background: Sequence[int] = (255, 255, 255)) -> tuple[int, ...]:
    """``color`` blended towards ``background`` by ``amount`` in [0, 1] (lines in viser have no opacity)."""
    mixed = (1.0 - amount) * np.asarray(color, float) + amount * np.asarray(background, float)
    return tuple(int(round(c)) for c in mixed)


def object_parts(kind: str, size: npt.ArrayLike) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The drawn parts of an object, ``{part: (centre offset (3,), full size (3,))}``: a box's floor and
    four walls, one block for any other kind."""
    sx, sy, sz = (float(s) for s in size)
    if kind != "box":
        return {"solid": (np.zeros(3), np.array([sx, sy, sz]))}
    w = min(VISUAL_WALL, sx / 4, sy / 4, sz / 4)
    return {
        "floor": (np.array([0.0, 0.0, (w - sz) / 2]), np.array([sx, sy, w])),
        "wall_px": (np.array([(sx - w) / 2, 0.0, 0.0]), np.array([w, sy, sz])),
        "wall_nx": (np.array([(w - sx) / 2, 0.0, 0.0]), np.array([w, sy, sz])),
        "wall_py": (np.array([0.0, (sy - w) / 2, 0.0]), np.array([sx - 2 * w, w, sz])),
        "wall_ny": (np.array([0.0, (w - sy) / 2, 0.0]), np.array([sx - 2 * w, w, sz])),
    }


def draw_objects(target: Target, objects: Iterable, root: str = "/objects") -> dict[str, ObjectNodes]:
    """Table objects (``studio.sim.scene.SceneObject``: name, kind, position, size), each a frame at its
    centre with its :func:`object_parts`."""
    _fresh_root(target, root)
    nodes: dict[str, ObjectNodes] = {}
    for obj in objects:
        color, opacity = OBJECT_COLOURS[obj.kind]
        frame = target.scene.add_frame(
            f"{root}/{obj.name}", show_axes=False, position=np.asarray(obj.position, float)
        )
        parts = [
            target.scene.add_box(
                f"{root}/{obj.name}/{part}",
                color=color,
                dimensions=size,
                opacity=opacity,
                position=offset,
                cast_shadow=obj.kind != "forbidden",
            )  # fmt: skip
            for part, (offset, size) in object_parts(obj.kind, obj.size).items()
        ]
        nodes[obj.name] = (frame, parts)
    return nodes


def draw_paths(
    target: Target,
    paths: Sequence[npt.ArrayLike],
    root: str = "/demonstrations/paths",
    *,
    colors: Sequence[Sequence[int]] | None = None,
    thickness: float = 0.004,
) -> list[viser.LineSegmentsHandle]:
    """Hand paths (each (T, 3)) as polylines, coloured :func:`demo_colour` 0, 1, ... unless ``colors``."""
    _fresh_root(target, root)
    colors = colors if colors is not None else [demo_colour(k) for k in range(len(paths))]
    return [
        target.scene.add_line_segments(f"{root}/path{k}", _segments(path), tuple(color), thickness=thickness)
        for k, (path, color) in enumerate(zip(paths, colors, strict=True))
    ]


def draw_ellipsoids(
    target: Target,
    means: npt.ArrayLike,
    covariances: npt.ArrayLike,
    root: str = "/model/gmm",
    *,
    n_std: float = 1.0,
    color: Sequence[int] = MODEL_COLOUR,
    opacity: float = 0.35,
) -> list[viser.IcosphereHandle]:
    """Gaussians (K, 3) means and (K, 3, 3) covariances as ellipsoids ``n_std`` standard deviations wide
    (2.3): a unit icosphere scaled by the square roots of the eigenvalues and turned by the eigenvectors.
    For a GMM on [t, x, y, z] pass ``means_[:, 1:4]`` and ``covariances_[:, 1:4, 1:4]``."""
    means, covariances = np.asarray(means, float), np.asarray(covariances, float)
    if means.ndim != 2 or means.shape[1] != 3 or covariances.shape != (len(means), 3, 3):
        raise ValueError(
            f"means, covariances: shapes {means.shape}, {covariances.shape}; expected (K, 3), (K, 3, 3)"
        )
    _fresh_root(target, root)
    handles = []
    for k, (mean, sigma) in enumerate(zip(means, covariances, strict=True)):
        eigenvalues, axes = np.linalg.eigh(0.5 * (sigma + sigma.T))
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        radii = n_std * np.sqrt(np.maximum(eigenvalues, 1e-12))
        handles.append(
            target.scene.add_icosphere(
                f"{root}/gaussian{k}",
                radius=1.0,
                color=tuple(color),
                scale=tuple(float(r) for r in radii),
                opacity=opacity,
                position=mean,
                wxyz=vtf.SO3.from_matrix(axes).wxyz,
                cast_shadow=False,
            )  # fmt: skip
        )
    return handles


def draw_tube(
    target: Target,
    path: npt.ArrayLike,
    name: str = "/model/gmr",
    *,
    radius: float | npt.ArrayLike = 0.006,
    color: Sequence[int] = (20, 60, 160),
    opacity: float | None = None,
) -> viser.MeshHandle:
    """A path (T, 3) as a tube, e.g. the GMR mean (2.4) with its standard deviation as ``radius`` (T,)."""
    _segments(path)
    vertices, faces = tube_mesh(path, radius)
    target.scene.remove_by_name(name)
    return target.scene.add_mesh_simple(name, vertices, faces, color=tuple(color), opacity=opacity)


def draw_trials(
    target: Target,
    paths: Sequence[npt.ArrayLike],
    best: int | None,
    root: str = "/trials/paths",
    *,
    color: Sequence[int] = TRIAL_COLOUR,
) -> list[viser.LineSegmentsHandle]:
    """Relearning trials (each (T, 3)) faded and thin; the ``best`` one (index or None) bright and thick."""
    handles = draw_paths(target, paths, root, colors=[fade(color, 0.7)] * len(paths), thickness=0.002)
    if best is not None:
        handles[best] = target.scene.add_line_segments(
            f"{root}/path{best}", _segments(paths[best]), tuple(color), thickness=0.008
        )
    return handles


def distinct(path: np.ndarray) -> np.ndarray:
    """``path`` (T, 3) without consecutive repeated points (a tube needs a direction at every point)."""
    path = np.asarray(path, dtype=float)
    return path[np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-6])]


def tube_radius(covariance: np.ndarray) -> np.ndarray:
    """A tube radius (T,) [m] from GMR covariances (T, 3, 3): the RMS standard deviation, clipped."""
    return np.clip(np.sqrt(np.trace(covariance, axis1=1, axis2=2) / 3.0), 0.003, 0.03)


def shown_trials(trials: list[tuple[int, float, Any]], best: int | None, count: int) -> list[tuple]:
    """The trials to draw: the latest ``count`` - 1 and the best (by reward when ``best`` is None)."""
    if not trials:
        return []
    if best is None:
        best = max(trials, key=lambda trial: trial[1])[0]
    others = [t for t in trials[-max(1, count) :] if t[0] != best]
    latest = others[len(others) - max(0, count - 1) :] if count > 1 else []
    chosen = [t for t in trials if t[0] == best][:1]
    return sorted(chosen + latest, key=lambda trial: trial[0])


def draw_model(target: Target, arrays: Mapping[str, np.ndarray]) -> None:
    """The hand frame's GMM as ellipsoids (2.3) and its GMR mean as a tube as wide as its spread (2.4)."""
    if "hand/means" not in arrays:
        return
    draw_ellipsoids(target, arrays["hand/means"], arrays["hand/covariances"], "/model/gmm")
    mean, cov = np.asarray(arrays["hand/gmr_mean"]), np.asarray(arrays["hand/gmr_cov"])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(mean, axis=0), axis=1) > 1e-6])
    draw_tube(
        target, mean[keep], "/model/gmr", radius=tube_radius(cov[keep]), color=(20, 60, 160), opacity=0.5
    )


def draw_reproduction(target: Target, hand_path: npt.ArrayLike, success: bool) -> None:
    """The last reproduction's simulated hand path as a tube, green or red, and a ball where a failure
    ended."""
    colour = SUCCESS_COLOUR if success else FAILURE_COLOUR
    target.scene.remove_by_name("/plan/reproduction")
    path = distinct(np.asarray(hand_path))
    if len(path) >= 2:  # a tube, to stand out from the demonstrations
        draw_tube(target, path, "/plan/reproduction", radius=0.008, color=colour)
    if not success and len(path):  # where it stopped, for a failure that ends soon after the start
        target.scene.add_icosphere("/plan/reproduction/end", radius=0.018, color=colour, position=path[-1])
