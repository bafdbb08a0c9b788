"""The gamma-balance IK's settings (3.30)-(3.33): the thesis's open loop against ours, on the stirring task's
teacher (fig. 3.9: at location B the balance gamma* lies inside (0, 1))."""

import numpy as np
import pytest

from studio.learn.ik import OURS_IK, THESIS_IK, GammaIK, gamma_rollout
from studio.learn.reproduce import reproduce
from studio.learn.task_model import fit_task_model
from studio.sim.robot import load_robot
from studio.tasks import stirring

ROBOT = "hoap3"
FRAMES = ("joints", "object:saucepan")


@pytest.fixture(scope="module", params=[1, 2, 3])
def stirring_model(request):
    demos = stirring.demonstrate(ROBOT, "right", 6, request.param)
    return fit_task_model(demos, FRAMES, 8, {f: 0.5 for f in FRAMES}, request.param)


def _search(model, ik: GammaIK):
    pan = stirring.default_scene(ROBOT, "right", location="B")["saucepan"].position
    rep = reproduce(model, {"right": load_robot(ROBOT).arm("right")}, objects={"saucepan": pan}, ik=ik)
    return rep.search


def test_the_stirring_cost_at_b_has_an_interior_minimum_in_the_thesis_setting(stirring_model) -> None:
    thesis, ours = _search(stirring_model, THESIS_IK), _search(stirring_model, OURS_IK)
    assert any(0.1 < m < 0.9 for m in thesis.minima), thesis.minima
    assert not any(0.1 < m < 0.9 for m in ours.minima), ours.minima  # ours: the minimum at an end
    assert ours.gamma > 0.9


def test_the_settings_name_each_difference() -> None:
    assert (THESIS_IK.feedback, THESIS_IK.null_gain) == (0.0, 0.0)
    assert (OURS_IK.feedback, OURS_IK.null_gain) == (0.2, 0.1)


def test_open_loop_follows_the_hand_steps_not_the_targets() -> None:
    arm = load_robot(ROBOT).arm("right")
    q0 = np.asarray(arm.rest, float)
    start = arm.hand_position(q0)
    path = start + np.linspace(0.0, 1.0, 20)[:, None] * np.array([0.0, 0.0, 0.01]) + np.array([0.005, 0, 0])
    joints = np.repeat(q0[None], 20, axis=0)
    open_loop = gamma_rollout(arm, q0, path, joints, 1.0, feedback=0.0, null_gain=0.0)
    closed = gamma_rollout(arm, q0, path, joints, 1.0, feedback=1.0, null_gain=0.0)
    end_open = arm.hand_position(open_loop[-1])
    end_closed = arm.hand_position(closed[-1])
    # the open loop keeps the 5 mm offset of the start (it integrates x. only); the closed loop removes it
    assert np.linalg.norm(end_open - (path[-1] - [0.005, 0, 0])) < 1e-3
    assert np.linalg.norm(end_closed - path[-1]) < 1e-3
