"""The re-plan cache: a reproduction after an object moved equals one computed afresh, also across threads."""

from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from studio.arm import posture as arm_posture
from studio.arm.ds_model import fit_ds_model
from studio.arm.rollout import reproduce_ds
from studio.exceptions import StudioError
from studio.sim import arm_collision
from studio.tasks.box import default_scene, demonstrate

ROBOT, ARM = "hoap3", "right"
OFFSETS = [(0, -0.04, 0), (0, -0.08, 0), (0.05, 0, 0), (0, 0, 0.1), (0.1, -0.1, 0), (0, -0.02, 0.05)]
"""Obstacle moves [m]: blocked (contact) and reached outcomes."""
FAILING = [(-0.05, 0, 0), (0, 0.03, 0), (0, 0.3, 0)]
"""Moves whose setup fails: the start touches, the goal is enclosed, the object overlaps the arm at home."""


@pytest.fixture(scope="module")
def model():
    return fit_ds_model(demonstrate(ROBOT, ARM, count=4, seed=1))


@pytest.fixture(scope="module")
def scene():
    return default_scene(ROBOT, ARM)


def _moved(scene, offset):
    return scene.moved("obstacle", scene["obstacle"].position + np.array(offset, float))


def _outcome(scene, model, **kwargs):
    """What a reproduction gives: its arrays and verdicts, or the error it raises."""
    try:
        r = reproduce_ds(ROBOT, ARM, scene, model=model, **kwargs)
    except StudioError as error:
        return (type(error).__name__, str(error))
    return (r.joint_angles, r.hand_path, r.success, r.contact, r.collided, r.reward, r.reason)


def _fresh(scene, model, monkeypatch, **kwargs):
    """:func:`_outcome` with empty caches, so the world is compiled at this scene's positions."""
    with monkeypatch.context() as patch:
        patch.setattr(arm_collision, "_POOL", arm_collision._Pool())
        patch.setattr(arm_posture, "_GOAL_POSTURES", OrderedDict())
        return _outcome(scene, model, **kwargs)


def _assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y)
        else:
            assert x == y


def test_replan_after_move_equals_fresh(scene, model, monkeypatch):
    _outcome(scene, model)  # Fills the cache at the original position.
    outcomes = []
    for offset in [*OFFSETS, *FAILING, OFFSETS[0]]:
        moved = _moved(scene, offset)
        cached = _outcome(moved, model)
        _assert_same(cached, _fresh(moved, model, monkeypatch))
        outcomes.append(cached)
    assert {o[2] for o in outcomes if len(o) > 2} == {True, False}  # Some reach the box, some hit.
    assert sum(len(o) == 2 for o in outcomes) == len(FAILING)
    assert "overlaps the robot's left wrist" in outcomes[-2][1]  # World's own check, on a reused world.


@pytest.mark.parametrize("method", ["potential-field", "learned-ds"])
def test_replan_other_methods_equal_fresh(scene, model, monkeypatch, method):
    _outcome(scene, model, method=method)
    for offset in OFFSETS[:3]:
        moved = _moved(scene, offset)
        _assert_same(_outcome(moved, model, method=method), _fresh(moved, model, monkeypatch, method=method))


def test_replan_with_physics_equals_fresh(scene, model, monkeypatch):
    _outcome(scene, model, physics=True, n_steps=150)
    moved = _moved(scene, OFFSETS[1])
    cached = _outcome(moved, model, physics=True, n_steps=150)
    _assert_same(cached, _fresh(moved, model, monkeypatch, physics=True, n_steps=150))


def test_before_step_moves_do_not_leak(scene, model):
    def remove_obstacle(k, state, context, collision):
        if k == 0:
            collision.move("obstacle", np.array([0.4, 0.3, 0.9]))

    plain = _outcome(scene, model)
    assert plain[3] is not None  # The obstacle blocks the default scene.
    cleared = _outcome(scene, model, before_step=remove_obstacle)
    assert cleared[3] is None
    _assert_same(_outcome(scene, model), plain)


def test_concurrent_replans_equal_serial(scene, model):
    scenes = [_moved(scene, offset) for offset in [*OFFSETS, *FAILING] * 2]
    serial = [_outcome(s, model) for s in scenes]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(lambda s: _outcome(s, model), scenes))
    for a, b in zip(serial, parallel, strict=True):
        _assert_same(a, b)
