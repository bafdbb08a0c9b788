"""The Rerun recording replays the robot (issue 13, point 7): view coordinates, and per demonstration and
reproduction a Transform3D per link from the arm's forward kinematics, read back with the Rerun SDK."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from studio.session.manager import SessionManager, recording_file
from studio.session.replay import REPLAY_HZ, arm_motion, replay_times
from studio.sim.robot import load_robot
from studio.store.folder import Store

LINKS = ("r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "hand")


def read_transforms(path: Path) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, list[str]]]:
    """Per entity its temporal Transform3D columns (``demo_time`` [s], ``translation``, ``quaternion``),
    and per entity the component columns of its static chunks."""
    temporal: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    static: dict[str, list[str]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.is_static:
            static[chunk.entity_path] += batch.schema.names
        elif "Transform3D:translation" in batch.schema.names:
            columns = temporal[chunk.entity_path]
            columns["demo_time"] += list(batch.column("demo_time").to_numpy().astype("int64") / 1e9)
            columns["translation"] += [v[0] for v in batch.column("Transform3D:translation").to_pylist()]
            columns["quaternion"] += [v[0] for v in batch.column("Transform3D:quaternion").to_pylist()]
    arrays = {e: {k: np.array(v) for k, v in cols.items()} for e, cols in temporal.items()}
    return arrays, static


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list, list]:
    root = tmp_path_factory.mktemp("sessions")
    manager = SessionManager(Store(root), recording=True)
    try:
        session = manager.create("hoap3", "right", task="box")
        session.auto_demonstrate(2, seed=1)
        session.train(components=2)
        reproduction = session.reproduce("gamma-ik")
        demos = [session.demonstrations[k] for k in sorted(session.demonstrations)]
        sid = session.id
    finally:
        manager.close()  # the file gets its footer
    return recording_file(sid, root), demos, [reproduction]


def test_the_recording_holds_the_arm_s_transforms(recorded: tuple[Path, list, list]) -> None:
    path, demos, reproductions = recorded
    transforms, static = read_transforms(path)
    assert "ViewCoordinates:xyz" in static["/world"]
    arm = load_robot("hoap3").arm("right")
    for k, demo in enumerate(demos):
        base = f"/world/demonstrations/{k}/arm"
        assert {e.rsplit("/", 1)[1] for e in transforms if e.startswith(base + "/")} == set(LINKS)
        keep = replay_times(demo.t)
        assert abs(len(keep) - demo.t[-1] * REPLAY_HZ) <= 2  # downsampled to ~20 Hz
        hand = transforms[f"{base}/hand"]
        order = np.argsort(hand["demo_time"])
        np.testing.assert_allclose(hand["demo_time"][order], demo.t[keep], atol=1e-6)
        expected = np.array([arm.hand_position(q) for q in demo.joint_angles[keep]])
        np.testing.assert_allclose(hand["translation"][order], expected, atol=1e-5)  # float32 in the file
        assert np.ptp(expected, axis=0).max() > 0.05  # the hand really moves
        elbow = transforms[f"{base}/r_elbow"]
        rotation = Rotation.from_quat(elbow["quaternion"][np.argsort(elbow["demo_time"])])
        bone = arm_motion(arm, demo.t, demo.joint_angles)["segments"][3]
        tip = elbow["translation"][np.argsort(elbow["demo_time"])] + rotation.apply(bone)
        np.testing.assert_allclose(tip, expected, atol=1e-4)  # the forearm's bone ends at the hand
        assert "LineStrips3D:strips" in static[f"{base}/r_elbow"]
    for reproduction in reproductions:
        base = f"/world/reproductions/{reproduction['id']}-{reproduction['method']}/arm"
        hand = transforms[f"{base}/hand"]
        q = np.asarray(reproduction["joint_angles"]).reshape(len(reproduction["t"]), -1)
        keep = replay_times(np.asarray(reproduction["t"]))
        expected = np.array([arm.hand_position(row) for row in q[keep]])
        np.testing.assert_allclose(hand["translation"][np.argsort(hand["demo_time"])], expected, atol=1e-5)


def test_a_recording_rebuilt_from_an_archive_replays_the_arm_too(tmp_path: Path) -> None:
    manager = SessionManager(Store(tmp_path / "a"), recording=False)
    session = manager.create("hoap3", "right", task="box")
    session.auto_demonstrate(1, seed=3)
    archive = manager.export(session.id)
    manager.close()
    manager = SessionManager(Store(tmp_path / "b"), recording=True)
    try:
        imported = manager.import_archive(archive).id
    finally:
        manager.close()
    transforms, static = read_transforms(recording_file(imported, tmp_path / "b"))
    assert "ViewCoordinates:xyz" in static["/world"]
    assert {e.rsplit("/", 1)[1] for e in transforms if e.startswith("/world/demonstrations/0/arm/")} == set(
        LINKS
    )
