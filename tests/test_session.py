"""Tests of studio.session.session and studio.session.job: commands, persistence, kinesthetic recording,
jobs, restart."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from studio.exceptions import Conflict, DemonstrationError, ModelError, NotFound, SceneError, StudioError
from studio.learn.improve.base import Rollout
from studio.learn.reproduce import fit_task_model, reproduce
from studio.session.manager import SessionManager
from studio.sim.robot import load_robot
from studio.store.folder import Store

ROOT = Path(__file__).resolve().parent.parent
GOAL = np.array([0.45, -0.45])
ROLLOUT_INPUTS = ("robot", "arm", "scene", "demonstrations", "model", "start", "seed")


class ReachProblem:
    """A 2-parameter relearning problem on arrays: reward -100 |p - GOAL|^2, success within 0.1 m.

    ``delay`` [s] slows every rollout, so that a job is still running when a test acts on it.
    """

    def __init__(self, delay: float = 0.0) -> None:
        self.delay = delay

    def initial_parameters(self) -> np.ndarray:
        return np.zeros(2)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.full(2, -1.0), np.full(2, 1.0)

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        del rng  # Unused: the problem is deterministic.
        time.sleep(self.delay)
        distance = float(np.linalg.norm(params - GOAL))
        path = np.linspace([0.0, 0.0, 0.4], [params[0], params[1], 0.4], 20)
        return Rollout(reward=-100.0 * distance**2, success=distance < 0.1, trajectory=path)


def toy_rollout(delay: float = 0.0) -> SimpleNamespace:
    """Stands in for studio.arm.rollout: 'ds' methods via constraint-ik, relearning on
    :class:`ReachProblem`."""

    def reproduce_ds(**kwargs: Any) -> Any:
        assert set(kwargs) == {*ROLLOUT_INPUTS, "method"}  # The adapter's contract.
        arm, start = kwargs["arm"], kwargs["start"]
        objects = {o.name: o.position for o in kwargs["scene"]}
        starts = None if start is None else {arm: start}
        kin = {arm: load_robot(kwargs["robot"]).arm(arm)}
        model = fit_task_model(kwargs["demonstrations"], n_components=1)  # The DS model is the rollout's.
        return reproduce(model, kin, starts, objects, "constraint-ik")

    def relearning_problem(**kwargs: Any) -> ReachProblem:
        assert set(kwargs) == set(ROLLOUT_INPUTS)
        return ReachProblem(delay)

    return SimpleNamespace(reproduce_ds=reproduce_ds, relearning_problem=relearning_problem)


def synthetic_demo(offset: float, samples: int = 30, order: tuple[int, ...] = (0, 1, 2, 3)) -> dict:
    """An upload payload: the right HOAP-3 arm moving from rest by ``offset`` rad on every joint, kept for
    training although it does not reach the box."""
    arm = load_robot("hoap3").arm("right")
    q = np.linspace(arm.rest, np.clip(arm.rest + offset, arm.lower, arm.upper), samples)
    return {
        "t": np.linspace(0.0, 2.0, samples).tolist(),
        "joint_names": [arm.joint_names[i] for i in order],
        "joint_angles": q[:, list(order)].tolist(),
        "keep": True,
    }


def state_hash(directory: Path) -> str:
    """Hash of every file of a session directory but its Rerun log (which records asynchronously)."""
    digest = hashlib.sha256()
    for path in sorted(directory.rglob("*")):
        if path.is_file() and not path.name.endswith(".rrd"):
            digest.update(path.relative_to(directory).as_posix().encode() + path.read_bytes())
    return digest.hexdigest()


def wait_for(condition: Any, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.02)


@pytest.fixture
def manager(tmp_path: Path):  # noqa: ANN201
    m = SessionManager(Store(tmp_path), recording=False, rollout=toy_rollout())
    yield m
    m.close()


def test_box_task_walkthrough_persists_and_reloads(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    s = m.create("hoap3", "right", "box")
    events: list[str] = []
    s.subscribe(lambda e: events.append(e.kind))
    demos = s.auto_demonstrate(3, seed=1)
    assert [d["index"] for d in demos] == [0, 1, 2] and all(d["source"] == "teacher" for d in demos)
    assert sorted(Store(tmp_path).files(s.id, "demonstrations")) == [
        f"demonstrations/{k}.npz" for k in range(3)
    ]
    info = s.train(components=2)
    assert info["components"] == {"joints": 2, "hand": 2, "object:box": 2}
    assert max(info["frame_weights"], key=info["frame_weights"].get) == "object:box"
    rep = s.reproduce("gamma-ik")
    assert rep["success"] and rep["reached_distance"] < 0.03 and 0.0 <= rep["H"] <= 1.0
    assert events == ["demonstration_recorded"] * 3 + ["model_trained", "reproduction"]
    before = {k: d.joint_angles.copy() for k, d in s.demonstrations.items()}
    model = s.model.to_dict()
    m.close()
    again = SessionManager(Store(tmp_path), recording=False).get(s.id)
    assert again.scene.to_dict() == s.scene.to_dict()
    assert all(np.array_equal(again.demonstrations[k].joint_angles, q) for k, q in before.items())
    assert again.model.to_dict() == model and again.model_info == info
    assert again.reproductions[0]["H"] == rep["H"]


def test_record_each_drag_is_kept_on_disk_and_only_a_boolean_is_taken(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    s = m.create()
    events: list[str] = []
    s.subscribe(lambda e: events.append(e.kind))
    assert s.summary()["record_each_drag"] is True
    assert s.set_record_each_drag(False)["record_each_drag"] is False
    s.set_record_each_drag(False)  # unchanged: nothing written, no event
    with pytest.raises(StudioError, match="record_each_drag"):
        s.set_record_each_drag("no")  # type: ignore[arg-type]
    m.close()
    assert SessionManager(Store(tmp_path), recording=False).get(s.id).record_each_drag is False
    assert events == ["preferences_changed"]


def test_watch_keys_hide_the_id_and_survive_a_restart(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    one, two = m.create(), m.create()
    key = m.watch_key(one.id)
    assert one.id not in key and key != m.watch_key(two.id) and len(key) == 24
    assert m.watched(key) is one
    with pytest.raises(NotFound, match="watch link"):
        m.watched(m.watch_key(two.id)[::-1])
    m.close()
    again = SessionManager(Store(tmp_path), recording=False)
    assert again.watch_key(one.id) == key and again.watched(key).id == one.id
    assert oct((tmp_path / ".studio-key").stat().st_mode & 0o777) == "0o600"
    again.close()


def test_kinesthetic_recording_follows_targets_and_is_on_disk_when_it_ends(manager: SessionManager) -> None:
    s = manager.create()
    s.start_recording()
    with pytest.raises(Conflict):
        s.start_recording()
    with pytest.raises(Conflict):
        s.set_scene([])
    start = np.array(s.recording_state()["hand"])
    target = start + np.array([0.0, 0.0, -0.04])
    for _ in range(10):
        state = s.set_target(target.tolist(), dt=0.05)
    assert np.linalg.norm(np.array(state["hand"]) - target) < 0.01
    assert state["elapsed"] == pytest.approx(0.5)
    demo = s.stop_recording()
    assert demo["source"] == "kinesthetic" and demo["samples"] == 51
    assert manager.store.files(s.id, "demonstrations") == ["demonstrations/0.npz"]
    assert manager.store.load_meta(s.id)["demonstrations"] == [0]
    with pytest.raises(Conflict):
        s.stop_recording()


def test_a_kinesthetic_demonstration_is_checked_against_the_task(manager: SessionManager) -> None:
    s = manager.create()
    goal = s.goal()  # over the box's opening (4.6)
    verdicts = []
    for end in (goal + np.array([-0.06, 0.0, 0.05]), goal):  # short of the box, behind and above; into it
        s.new_start(seed=len(verdicts))
        s.start_recording()
        start = np.array(s.recording_state()["hand"])
        above = end + np.array([0.0, 0.0, 0.06])
        for k in range(45):  # over the end point, then down onto it, as a hand drag goes
            s.set_target((start + (above - start) * min(1.0, (k + 1) / 25) if k < 25 else end).tolist())
        verdicts.append(s.stop_recording())
    assert [(v["check"]["reached"], v["used"]) for v in verdicts] == [(False, False), (True, True)]
    assert verdicts[1]["check"]["smooth"] and verdicts[1]["check"]["duration"] == pytest.approx(2.25)
    assert s.train(components=1)["demonstrations"] == [1]  # the one that missed is left out
    assert manager.store.load_meta(s.id)["checks"]["0"]["reached"] is False  # on disk with it


def test_upload_reorders_joints_and_computes_the_hand_path(manager: SessionManager) -> None:
    s = manager.create()
    arm = load_robot("hoap3").arm("right")
    view = s.upload_demonstration(synthetic_demo(0.2, order=(2, 0, 3, 1)))
    demo = s.demonstrations[view["index"]]
    expected = np.linspace(arm.rest, arm.rest + 0.2, 30)
    np.testing.assert_allclose(demo.joint_angles, expected, atol=1e-12)
    np.testing.assert_allclose(demo.hand_path[-1], arm.hand_position(expected[-1]), atol=1e-12)
    np.testing.assert_allclose(demo.objects["box"][0], s.scene["box"].position)
    before = state_hash(manager.store.root / s.id)
    bad = synthetic_demo(0.2)
    bad["joint_names"][0] = "l_elbow"
    with pytest.raises(DemonstrationError, match="joint_names"):
        s.upload_demonstration(bad)
    too_far = synthetic_demo(0.2)
    too_far["joint_angles"][5][0] = 9.0
    with pytest.raises(DemonstrationError, match="joint limits"):
        s.upload_demonstration(too_far)
    assert state_hash(manager.store.root / s.id) == before
    s.delete_demonstration(view["index"])
    with pytest.raises(NotFound):
        s.delete_demonstration(view["index"])
    assert s.summary()["demonstrations"] == [] and s.summary()["deleted_demonstrations"] == [0]
    assert manager.store.files(s.id, "demonstrations") == ["demonstrations/0.npz"]  # kept for the undo


def test_scene_overlapping_the_robot_is_refused_and_nothing_changes(manager: SessionManager) -> None:
    s = manager.create()
    before = state_hash(manager.store.root / s.id)
    arm_rest = load_robot("hoap3").arm("right").hand_position(load_robot("hoap3").arm("right").rest)
    blocks_hand = {"name": "wall", "kind": "obstacle", "position": list(arm_rest), "size": [0.06, 0.06, 0.2]}
    with pytest.raises(SceneError, match="overlaps the robot"):
        s.set_scene([s.scene["box"].to_dict(), blocks_hand])
    assert state_hash(manager.store.root / s.id) == before and s.scene.names == ("box",)


def test_relearning_job_emits_trials_succeeds_and_refuses_a_second(manager: SessionManager) -> None:
    s = manager.create()
    for offset in (0.1, 0.2):
        s.upload_demonstration(synthetic_demo(offset))
    with pytest.raises(ModelError):
        manager.create().start_relearning()
    s.train(components=1)
    seen: list[tuple[str, Any]] = []
    done = threading.Event()
    s.subscribe(lambda e: (seen.append((e.kind, e.data.get("index"))), e.kind == "job_done" and done.set()))
    job = s.start_relearning("taguchi", budget=60, seed=3)
    assert job["status"] == "running"
    assert done.wait(30)
    final = s.job(job["id"])
    assert final["status"] == "done" and final["success"] and final["reason"] == "success"
    trials = [i for kind, i in seen if kind == "trial"]
    assert trials == list(range(len(final["trials"]))) and seen[-1][0] == "job_done"
    on_disk = manager.store.load_json(s.id, f"runs/{job['id']}.json")
    trials_on_disk = manager.store.load_json_lines(s.id, f"runs/{job['id']}-trials.jsonl")
    assert on_disk["status"] == "done" and len(trials_on_disk) == len(trials)
    manager.rollout.relearning_problem = lambda **kwargs: ReachProblem(delay=0.05)
    slow = s.start_relearning("cmaes", budget=500, seed=0, stop_on_success=False)
    with pytest.raises(Conflict):
        s.start_relearning("taguchi", budget=5)
    wait_for(lambda: len(s.job(slow["id"])["trials"]) >= 2)
    cancelled = s.cancel_job(slow["id"])
    assert cancelled["status"] == "cancelled" and cancelled["best_reward"] is not None
    assert 2 <= len(cancelled["trials"]) < 500
    with pytest.raises(NotFound):
        s.job("deadbeef")


def test_sim_methods_go_through_the_rollout_adapter(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False, rollout=toy_rollout())
    s = m.create()
    for offset in (0.1, 0.2):
        s.upload_demonstration(synthetic_demo(offset))
    s.train(components=1)
    result = s.reproduce("potential-field")
    assert result["method"] == "potential-field" and len(result["joint_angles"]) == 100
    plain = SessionManager(Store(tmp_path), recording=False).get(s.id)
    try:
        plain.rollout.function("reproduce_ds")
    except StudioError as error:
        assert "studio.arm.rollout" in str(error)
        with pytest.raises(StudioError, match="studio.arm.rollout"):
            plain.reproduce("ds")
    m.close()


def test_configure_keeps_the_demonstrations_of_another_arm(manager: SessionManager) -> None:
    s = manager.create()
    assert s.configure(arm="left")["scene"]["objects"][0]["position"][1] > 0  # The box follows the arm.
    s.configure(arm="right")
    s.upload_demonstration(synthetic_demo(0.1))
    left = s.configure(arm="left")  # The right arm's demonstration stays, mirrored for the left (3.4.3).
    assert left["demonstrations"] == [0] and left["teaching"]["mode"] == "imitation"
    assert s.train(components=1)["teaching"] == "imitation"
    assert s.model is not None and s.model.arm == "left"
    right = s.configure(arm="right")["teaching"]
    assert right["mode"] == "own" and right["trained_on"] == [0]
    assert s.configure(task=None)["scene"]["objects"] == []


CRASH_SCRIPT = """
import sys, time
sys.path.insert(0, {tests!r})
from test_session import toy_rollout
from studio.session.manager import SessionManager
from studio.store.folder import Store
m = SessionManager(Store({root!r}), recording=False, rollout=toy_rollout(delay=0.05))
job = m.get({session!r}).start_relearning("cmaes", budget=1000, seed=0, stop_on_success=False)
print(job["id"], flush=True)
time.sleep(60)
"""


def test_a_job_running_when_the_process_dies_is_reported_interrupted(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    s = m.create()
    s.upload_demonstration(synthetic_demo(0.1))
    s.train(components=1)
    m.close()
    script = CRASH_SCRIPT.format(tests=str(ROOT / "tests"), root=str(tmp_path), session=s.id)
    child = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script)], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
    try:
        job_id = child.stdout.readline().strip()
        runs = tmp_path / s.id / "runs" / f"{job_id}-trials.jsonl"
        wait_for(lambda: runs.is_file() and '"index":2' in runs.read_text().replace(" ", ""))
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    again = SessionManager(Store(tmp_path), recording=False).get(s.id)
    job = again.job(job_id)
    assert job["status"] == "interrupted" and len(job["trials"]) >= 3 and job["best_reward"] is not None
    assert len(again.demonstrations) == 1 and again.model is not None
    assert Store(tmp_path).load_json(s.id, f"runs/{job_id}.json")["status"] == "interrupted"


def test_new_start_moves_the_arm_near_rest_seeded_and_records_nothing(manager: SessionManager) -> None:
    s = manager.create()
    arm = load_robot("hoap3").arm("right")
    first = s.new_start(seed=3)["joint_angles"]
    again = s.new_start(seed=3)["joint_angles"]
    other = s.new_start(seed=4)["joint_angles"]
    assert first == pytest.approx(again) and not np.allclose(first, other)
    assert np.all(np.abs(np.array(first) - arm.rest) < 1.5)  # near rest (offset + 0.15 rad spread)
    with s.lock:
        assert not s.world().arm_contacts()  # clear of the table and the box
    assert not s.demonstrations and not s.recording_state()["recording"]
    s.start_recording()
    with pytest.raises(Conflict):
        s.new_start(seed=5)


def test_a_box_out_of_reach_is_reported_by_try_and_by_practice(tmp_path: Path) -> None:
    m = SessionManager(Store(tmp_path), recording=False)
    try:
        s = m.create()
        s.auto_demonstrate(3, seed=1)
        s.train(components=2)
        objects = [o.to_dict() for o in s.scene]
        objects[0]["position"] = [0.18, 0.089, 0.325]  # across the table, on the other arm's side
        s.set_scene(objects)
        rep = s.reproduce("ds")
        assert rep["out_of_reach"] and not rep["success"]
        job = s.start_relearning(budget=5)
        wait_for(lambda: s.job(job["id"])["status"] != "running")
        done = s.job(job["id"])
        assert done["status"] == "failed" and "out of reach" in done["error"] and not done["trials"]
    finally:
        m.close()
