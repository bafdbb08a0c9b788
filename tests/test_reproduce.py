"""Fitting a task model over frames and reproducing it with either arm in new situations (3.4.3-3.4.5)."""

import json

import numpy as np
import pytest

from studio.exceptions import DemonstrationError, InvalidInput
from studio.learn.ik import forward_many
from studio.learn.kinematics import Hoap3ArmGeometry
from studio.learn.reproduce import DemoArrays, Reproduction, TaskModel, fit_task_model, reproduce

T = 60
TIME = np.linspace(0.0, 2.0, T)
S = 3 * (TIME / 2) ** 2 - 2 * (TIME / 2) ** 3
RIGHT_SHOULDER = np.array([0.0, -0.1, 0.0])
START = np.array([0.06, -0.14, -0.2])
CUP = np.array([0.18, -0.10, -0.08])
LIFT = np.array([0.0, 0.0, 0.02])  # the hand ends 2 cm above the object


def _right(shoulder=RIGHT_SHOULDER) -> Hoap3ArmGeometry:
    return Hoap3ArmGeometry("right", shoulder=shoulder)


def _arms() -> dict[str, Hoap3ArmGeometry]:
    return {"right": _right(), "left": Hoap3ArmGeometry("left", shoulder=RIGHT_SHOULDER * [1, -1, 1])}


def _reach(arm: Hoap3ArmGeometry, cup: np.ndarray, alpha: float, start: np.ndarray = START) -> DemoArrays:
    """A right-arm reach from `start` to above `cup`, posture set by the elbow angle alpha^e (3.13)."""
    path = start + np.outer(S, cup + LIFT - start)
    q = np.array([arm.inverse(p, alpha) for p in path])
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
    return DemoArrays(
        t=TIME,
        joint_angles=q,
        hand_path=forward_many(arm, q)[0],
        objects={"cup": np.tile(cup, (T, 1))},
        gripper=(TIME > 1.5).astype(float),
        arm="right",
    )


def _check(r: Reproduction, arms: dict[str, Hoap3ArmGeometry]) -> None:
    arm = arms[r.arm]
    assert np.all(r.joint_angles >= arm.lower) and np.all(r.joint_angles <= arm.upper)
    assert np.all(np.abs(np.diff(r.joint_angles, axis=0)) <= arm.velocity_limit * (r.t[1] - r.t[0]) + 1e-12)
    assert np.all(np.isfinite(r.joint_angles)) and np.isfinite(r.H) and 0.0 <= r.H <= 1.0
    np.testing.assert_allclose(r.hand_path, forward_many(arm, r.joint_angles)[0])


@pytest.fixture(scope="module")
def reach_model() -> TaskModel:
    """Reaches for cups 3 cm apart: the hand-object frame is consistent at the end, the hand path is not."""
    cups = [CUP + [dx, dy, 0.0] for dx in (-0.02, 0.02) for dy in (-0.03, 0.0, 0.03)]
    demos = [_reach(_right(), c, 0.5) for c in cups]
    return fit_task_model(demos, n_components=4, alphas=(0.05, 0.05, 0.9), seed=0)


def test_hand_frame_constant_joints_vary() -> None:
    """Same hand path with different elbow angles: the hand frame matters and the reproduction follows it."""
    demos = [_reach(_right(), CUP, alpha) for alpha in (0.45, 0.8, 1.15, 1.5)]
    model = fit_task_model(demos, frames=("joints", "hand"), n_components=4, alphas=(0.5, 0.5, 0.0))
    assert model.frame_weights["hand"] > model.frame_weights["joints"] + 0.3
    arms = {"right": _right(RIGHT_SHOULDER + [0.02, 0.0, 0.02])}  # moved: the two frames now disagree
    target = model.generalized["hand"].mean
    for method in ("gamma-ik", "constraint-ik"):
        r = reproduce(model, arms, method=method)
        _check(r, arms)
        assert np.linalg.norm(r.hand_path - target, axis=1).mean() < 5e-3
    assert r.H_per_frame["hand"] < r.H_per_frame["joints"]
    assert reproduce(model, arms).gamma > 0.5


def test_joint_frame_constant_hand_varies() -> None:
    """Same joint motion from shoulders 8 cm apart: the joint frame matters and the reproduction follows."""
    offsets = [[0.0, -0.04, -0.04], [0.0, 0.04, -0.04], [0.0, -0.04, 0.04], [0.0, 0.04, 0.04]]
    base = _reach(_right(), CUP, 0.5)
    demos = [
        DemoArrays(t=TIME, joint_angles=base.joint_angles, hand_path=base.hand_path + o, arm="right")
        for o in offsets
    ]
    model = fit_task_model(demos, frames=("joints", "hand"), n_components=4, alphas=(0.5, 0.5, 0.0))
    assert model.frame_weights["joints"] > model.frame_weights["hand"] + 0.3
    arms = {"right": _right(RIGHT_SHOULDER + [0.03, 0.0, 0.03])}
    target = model.generalized["joints"].mean
    for method in ("gamma-ik", "constraint-ik"):
        r = reproduce(model, arms, method=method)
        _check(r, arms)
        assert np.sqrt(np.mean((r.joint_angles - target) ** 2)) < 0.02
    assert reproduce(model, arms).gamma < 0.5


@pytest.mark.parametrize("method", ["gamma-ik", "constraint-ik"])
def test_reaches_an_object_moved_5_cm(reach_model: TaskModel, method: str) -> None:
    assert reach_model.relevance["object:cup"][-1] > reach_model.relevance["hand"][-1]
    arms = {"right": _right()}
    cup = CUP + [0.0, -0.08, 0.0]  # 5 cm beyond the nearest demonstrated cup
    r = reproduce(reach_model, arms, objects={"cup": cup}, method=method)
    _check(r, arms)
    assert np.linalg.norm(r.hand_path[-1] - (cup + LIFT)) < 0.01
    switch = np.flatnonzero(np.diff(r.gripper))  # closes once, when the demonstrations did
    assert r.gripper[0] == 0.0 and switch.size == 1
    assert abs(reach_model.t[switch[0]] - 1.5) < 2 * (reach_model.t[1] - reach_model.t[0])


def test_follows_a_moving_object(reach_model: TaskModel) -> None:
    arms = {"right": _right()}
    velocity = np.array([0.0, -0.02, 0.01])  # [m/s] over 2 s
    r = reproduce(
        reach_model, arms, objects={"cup": CUP}, method="constraint-ik", object_velocity={"cup": velocity}
    )
    _check(r, arms)
    assert np.linalg.norm(r.hand_path[-1] - (CUP + 2.0 * velocity + LIFT)) < 0.01


@pytest.mark.parametrize("method", ["gamma-ik", "constraint-ik"])
def test_chooses_the_arm_on_the_object_side(reach_model: TaskModel, method: str) -> None:
    arms = _arms()
    left = reproduce(reach_model, arms, objects={"cup": CUP * [1, -1, 1]}, method=method)
    _check(left, arms)
    assert left.arm == "left" and left.per_arm_H["left"] < left.per_arm_H["right"]
    assert np.linalg.norm(left.hand_path[-1] - (CUP * [1, -1, 1] + LIFT)) < 0.01
    if method == "constraint-ik":
        right = reproduce(reach_model, arms, objects={"cup": CUP}, method=method)
        assert right.arm == "right" and right.per_arm_H["right"] < right.per_arm_H["left"]


def test_json_round_trip(reach_model: TaskModel) -> None:
    restored = TaskModel.from_dict(json.loads(json.dumps(reach_model.to_dict())))
    a = reproduce(reach_model, _arms(), objects={"cup": CUP}, method="constraint-ik")
    b = reproduce(restored, _arms(), objects={"cup": CUP}, method="constraint-ik")
    np.testing.assert_allclose(a.joint_angles, b.joint_angles, atol=1e-12)
    assert a.H_per_frame == pytest.approx(b.H_per_frame)
    for name, w in reach_model.variable_weights.items():
        np.testing.assert_allclose(restored.variable_weights[name], w)


def test_identical_and_single_demonstrations_stay_finite() -> None:
    demo = _reach(_right(), CUP, 0.5)
    arms = _arms()
    for demos in ([demo, demo, demo], [demo]):
        model = fit_task_model(demos, n_components=5)
        for w in model.variable_weights.values():
            assert np.all(np.isfinite(w))
        for method in ("gamma-ik", "constraint-ik"):
            r = reproduce(model, arms, objects={"cup": CUP}, method=method)
            _check(r, arms)
            assert r.arm == "right"
            assert np.linalg.norm(r.hand_path[-1] - (CUP + LIFT)) < 0.01


def test_missing_object_is_weighted_zero_and_bad_input_raises(reach_model: TaskModel) -> None:
    r = reproduce(reach_model, {"right": _right()}, method="constraint-ik")
    assert "object:cup" not in r.H_per_frame
    with pytest.raises(InvalidInput, match="method"):
        reproduce(reach_model, {"right": _right()}, method="genetic")
    with pytest.raises(InvalidInput, match="objects"):
        reproduce(reach_model, {"right": _right()}, objects={"cup": [0.1, 0.2]})
    with pytest.raises(InvalidInput, match="arms"):
        reproduce(reach_model, {})
    demo = _reach(_right(), CUP, 0.5)
    with pytest.raises(InvalidInput, match="sum to 1"):
        fit_task_model([demo], n_components=2, alphas=(0.5, 0.5, 0.5))
    with pytest.raises(DemonstrationError):
        fit_task_model([])
    bad = DemoArrays(t=TIME, joint_angles=demo.joint_angles * np.nan, hand_path=demo.hand_path)
    with pytest.raises(DemonstrationError, match="finite"):
        fit_task_model([bad], n_components=2)


def test_constraint_ik_in_pca_latent_spaces() -> None:
    """(3.51)-(3.53): frames encoded in PCA latent spaces; the joints move only along latent directions."""
    cups = [CUP + [dx, dy, 0.0] for dx in (-0.02, 0.02) for dy in (-0.03, 0.0, 0.03)]
    demos = [_reach(_right(), c, 0.5) for c in cups]
    model = fit_task_model(demos, n_components=4, alphas=(0.05, 0.05, 0.9), latent=True)
    a_theta = model.spaces["joints"].components_
    assert a_theta.shape[1] < 4
    arms = {"right": _right()}
    cup = CUP + [0.0, -0.05, 0.0]
    r = reproduce(model, arms, objects={"cup": cup}, method="constraint-ik")
    _check(r, arms)
    outside = (r.joint_angles - r.joint_angles[0]) @ (np.eye(4) - a_theta @ a_theta.T)
    np.testing.assert_allclose(outside, 0.0, atol=1e-9)
    assert np.linalg.norm(r.hand_path[-1] - (cup + LIFT)) < 0.01
    restored = TaskModel.from_dict(json.loads(json.dumps(model.to_dict())))
    again = reproduce(restored, arms, objects={"cup": cup}, method="constraint-ik")
    np.testing.assert_allclose(again.joint_angles, r.joint_angles, atol=1e-12)
