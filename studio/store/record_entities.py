"""What a session's Rerun recording shows: entity paths, colours, the blueprint, one function per kind.

Entities (``rerun rrd print -v`` lists them)::

    log/commands                          text log of the learner's commands
    log/results                           text log of reproductions and trials
    world/scene/<object>                  boxes of the scene objects (cleared and redrawn on each change)
    world                                 view coordinates: x forward, y left, z up (right-handed)
    world/demonstrations/<k>/hand_path    3-D hand path; .../hand moves along it on the demo_time timeline
    world/demonstrations/<k>/arm/<link>   the arm's links (bone and joint), posed by a Transform3D per link
                                          on demo_time: the robot replays the demonstration
    curves/demonstrations/<k>/joint_angles  joint angles over demo_time [rad]
    world/gmm/<frame>                     the GMM's Gaussians as 1-sigma ellipsoids (3.19)
    world/gmr/<frame>/mean, /envelope     GMR mean (3.22), 1-sigma covariance ellipsoids along it (3.24)
    curves/gmr/<frame>/mean, /std         the same over demo_time
    world/reproductions/<name>/hand_path  each reproduction; curves/reproductions/<name>/joint_angles
    world/reproductions/<name>/arm/<link> the arm replaying it, as for a demonstration
    world/relearning/<job>/trial          each trial's hand path on the "trial" timeline
    curves/relearning/<job>/reward, /best_reward   the reward curve over trials

Timelines: ``trial`` (sequence), ``demo_time`` (duration, seconds from the demonstration's start) and
``wall_clock`` (timestamp of the call).

Each ``draw_*`` function logs to a :class:`rerun.RecordingStream` at the time already set on it; only the
writer thread of :class:`studio.store.record.Recorder` calls them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

_KIND_COLORS = {
    "box": (200, 140, 60),
    "obstacle": (200, 60, 60),
    "dot": (60, 160, 220),
    "forbidden": (150, 60, 200),
}
_PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]
_SUCCESS_COLORS = {True: (40, 180, 80), False: (220, 50, 50)}


def default_blueprint() -> rrb.Blueprint:
    """The 3-D scene beside the curves (reward, joint angles, GMR, reproductions) and the text log."""
    curves = rrb.Tabs(
        rrb.TimeSeriesView(origin="/curves/relearning", name="Reward per trial"),
        rrb.TimeSeriesView(origin="/curves/demonstrations", name="Demonstrations"),
        rrb.TimeSeriesView(origin="/curves/gmr", name="GMR"),
        rrb.TimeSeriesView(origin="/curves/reproductions", name="Reproductions"),
    )
    side = rrb.Vertical(curves, rrb.TextLogView(origin="/log", name="Commands"), row_shares=[3, 1])
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="Scene"), side, column_shares=[3, 2])
    )


def _part(name: object) -> str:
    return rr.escape_entity_path_part(str(name))


def _ellipsoids(
    centers: np.ndarray, covariances: np.ndarray, color: tuple[int, ...], label: str | None = None
) -> rr.Ellipsoids3D:
    """1-sigma ellipsoids of Gaussians: axes along the eigenvectors, half sizes sqrt(eigenvalues)."""
    eigenvalues, eigenvectors = np.linalg.eigh(0.5 * (covariances + np.swapaxes(covariances, -1, -2)))
    eigenvectors[np.linalg.det(eigenvectors) < 0, :, 0] *= -1.0  # Proper rotations only.
    return rr.Ellipsoids3D(
        centers=centers,
        half_sizes=np.sqrt(np.clip(eigenvalues, 0.0, None)),
        quaternions=Rotation.from_matrix(eigenvectors).as_quat(),  # xyzw, as Rerun wants.
        colors=[(*color, 90)],
        fill_mode="majorwireframe",
        labels=None if label is None else [label],
    )


def _over_demo_time(rec: rr.RecordingStream, entity: str, t: np.ndarray, values: np.ndarray) -> None:
    rec.send_columns(
        entity, indexes=[rr.TimeColumn("demo_time", duration=t)], columns=rr.Scalars.columns(scalars=values)
    )


def draw_view_coordinates(rec: rr.RecordingStream) -> None:
    """The world's axes: x forward, y left, z up (the robots' frame), for every 3-D view."""
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def draw_arm(
    rec: rr.RecordingStream,
    owner: str,
    name: object,
    t: Any,
    links: Sequence[str],
    translations: Any,
    quaternions: Any,
    segments: Any,
) -> None:
    """The arm of a demonstration or reproduction (``owner`` "demonstrations" or "reproductions"): per link
    a bone from its origin to the next link's and a joint ball, fixed in the link's frame, and the link's
    pose (world) over demo_time; t (S,) [s], translations (S, L, 3) [m], quaternions (S, L, 4) xyzw."""
    t, p, r, bones = (np.asarray(a, float) for a in (t, translations, quaternions, segments))
    base = f"world/{owner}/{_part(name)}/arm"
    for k, link in enumerate(links):
        entity = f"{base}/{_part(link)}"
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn("demo_time", duration=t)],
            columns=rr.Transform3D.columns(translation=p[:, k], quaternion=r[:, k]),
        )
        joint = rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.012], colors=[(70, 70, 70)])
        if np.linalg.norm(bones[k]) > 1e-6:
            bone = rr.LineStrips3D([[[0.0, 0.0, 0.0], bones[k]]], radii=[0.008], colors=[(150, 150, 160)])
            rec.log(entity, joint, bone, static=True)
        else:
            rec.log(entity, joint, static=True)


def draw_command(rec: rr.RecordingStream, text: str) -> None:
    """A command given by the learner, in the text log."""
    rec.log("log/commands", rr.TextLog(str(text), level=rr.TextLogLevel.INFO))


def draw_scene(rec: rr.RecordingStream, objects: Sequence[dict[str, Any]]) -> None:
    """The objects on the table as boxes, the earlier ones cleared."""
    rec.log("world/scene", rr.Clear(recursive=True))
    for obj in objects:
        kind = str(obj.get("kind", "box"))
        rec.log(
            f"world/scene/{_part(obj['name'])}",
            rr.Boxes3D(
                centers=[np.asarray(obj["position"], float)],
                half_sizes=[np.asarray(obj["size"], float) / 2.0],
                labels=[f"{obj['name']} ({kind})"],
                colors=[_KIND_COLORS.get(kind, (128, 128, 128))],
                fill_mode="majorwireframe" if kind == "forbidden" else "solid",
            ),
        )


def draw_demonstration(
    rec: rr.RecordingStream,
    index: int,
    t: Any,
    joint_names: Sequence[str],
    joint_angles: Any,
    hand_path: Any,
) -> None:
    """A demonstration's hand path, the hand moving along it, and its joint angles over demo_time."""
    t, q, x = (np.asarray(a, float) for a in (t, joint_angles, hand_path))
    color = _PALETTE[int(index) % len(_PALETTE)]
    base = f"world/demonstrations/{_part(index)}"
    rec.log(f"{base}/hand_path", rr.LineStrips3D([x], colors=[color], labels=[f"demonstration {index}"]))
    rec.send_columns(
        f"{base}/hand",
        indexes=[rr.TimeColumn("demo_time", duration=t)],
        columns=rr.Points3D.columns(positions=x),
    )
    curve = f"curves/demonstrations/{_part(index)}/joint_angles"
    rec.log(curve, rr.SeriesLines(names=[str(n) for n in joint_names]), static=True)
    _over_demo_time(rec, curve, t, q.reshape(len(t), -1))


def draw_gmm(rec: rr.RecordingStream, frame: str, means: Any, covariances: Any) -> None:
    """The GMM's Gaussians as 1-sigma ellipsoids (3.19)."""
    means, covariances = np.asarray(means, float), np.asarray(covariances, float)
    rec.log(f"world/gmm/{_part(frame)}", _ellipsoids(means, covariances, (90, 110, 230), f"GMM {frame}"))


def draw_gmr(rec: rr.RecordingStream, frame: str, t: Any, mean: Any, covariance: Any) -> None:
    """The GMR mean (3.22) with 1-sigma ellipsoids along it (3.24), in the world and over demo_time."""
    t, mean, covariance = (np.asarray(a, float) for a in (t, mean, covariance))
    base = f"gmr/{_part(frame)}"
    rec.log(f"world/{base}/mean", rr.LineStrips3D([mean], colors=[(20, 20, 20)], labels=[f"GMR {frame}"]))
    every = np.unique(np.linspace(0, len(t) - 1, min(len(t), 25)).astype(int))
    rec.log(f"world/{base}/envelope", _ellipsoids(mean[every], covariance[every], (120, 120, 120)))
    rec.log(f"curves/{base}/mean", rr.SeriesLines(names=["x", "y", "z"]), static=True)
    rec.log(f"curves/{base}/std", rr.SeriesLines(names=["x", "y", "z"]), static=True)
    _over_demo_time(rec, f"curves/{base}/mean", t, mean)
    _over_demo_time(rec, f"curves/{base}/std", t, np.sqrt(np.clip(np.diagonal(covariance, 0, 1, 2), 0, None)))


def draw_reproduction(
    rec: rr.RecordingStream,
    name: str,
    t: Any,
    hand_path: Any,
    joint_angles: Any,
    success: bool,
    cost: float,
    joint_names: Sequence[str] | None,
) -> None:
    """A reproduction's hand path, coloured by success, its joint angles, and a line in the results log."""
    t, x, q = (np.asarray(a, float) for a in (t, hand_path, joint_angles))
    q = q.reshape(len(t), -1)
    outcome = "success" if success else "failure"
    label = f"{name}: {outcome}, H = {float(cost):.4g}"
    rec.log(
        f"world/reproductions/{_part(name)}/hand_path",
        rr.LineStrips3D([x], colors=[_SUCCESS_COLORS[bool(success)]], labels=[label]),
    )
    curve = f"curves/reproductions/{_part(name)}/joint_angles"
    names = [str(n) for n in joint_names] if joint_names is not None else [f"q{j}" for j in range(q.shape[1])]
    rec.log(curve, rr.SeriesLines(names=names), static=True)
    _over_demo_time(rec, curve, t, q)
    rec.log("log/results", rr.TextLog(f"reproduction {label}", level=rr.TextLogLevel.INFO))


def draw_trials(
    rec: rr.RecordingStream,
    job: str,
    wall_clocks: Sequence[float],
    indices: Sequence[int],
    rewards: Sequence[float],
    bests: Sequence[float],
    successes: Sequence[bool],
    hand_paths: Sequence[Any],
) -> None:
    """Trials of a relearning job, one row each on the "trial" timeline (and the wall clock): hand path,
    reward, best reward so far; sent as columns, one call per entity for all the trials given."""
    indexes = [
        rr.TimeColumn("wall_clock", timestamp=np.asarray(wall_clocks, float)),
        rr.TimeColumn("trial", sequence=np.asarray(indices, np.int64)),
    ]
    part = _part(job)
    colors = [_SUCCESS_COLORS[bool(s)] for s in successes]
    strips = rr.LineStrips3D.columns(strips=[np.asarray(p, float) for p in hand_paths], colors=colors)
    rec.send_columns(f"world/relearning/{part}/trial", indexes, strips)
    rec.send_columns(f"curves/relearning/{part}/reward", indexes, rr.Scalars.columns(scalars=rewards))
    rec.send_columns(f"curves/relearning/{part}/best_reward", indexes, rr.Scalars.columns(scalars=bests))
    texts = [
        f"job {job} trial {i}: reward {r:.4g}, {'success' if s else 'failure'}"
        for i, r, s in zip(indices, rewards, successes, strict=True)
    ]
    rec.send_columns("log/results", indexes, rr.TextLog.columns(text=texts))
