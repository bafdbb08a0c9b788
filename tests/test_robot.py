"""studio.sim.robot: loading by name, arms as chains, hand kinematics against MuJoCo and finite
differences."""

import shutil

import mujoco
import numpy as np
import pytest

from studio.exceptions import RobotError
from studio.sim.robot import ROBOTS, ROBOTS_DIR, Robot, load_robot

SIDES = ("left", "right")


def arms():
    return [(name, side) for name in ROBOTS for side in SIDES]


def mujoco_hand(robot: Robot, arm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hand-site position and Jacobian columns of the arm's joints from MuJoCo's scene model."""
    model = robot.mj_model
    data = mujoco.MjData(model)
    data.qpos[:] = robot.home
    dofs = [model.joint(name).dofadr[0] for name in arm.joint_names]
    for name, angle in zip(arm.joint_names, q, strict=True):
        data.qpos[model.joint(name).qposadr[0]] = angle
    mujoco.mj_forward(model, data)
    jac = np.zeros((3, model.nv))
    site = model.site(arm.hand_site).id
    mujoco.mj_jacSite(model, data, jac, None, site)
    return data.site_xpos[site].copy(), jac[:, dofs]


def test_robots_load_by_name_once():
    assert ROBOTS == ("hoap3", "hoap2", "robota2")
    robot = load_robot("hoap3")
    assert load_robot("hoap3") is robot
    assert robot.name == "hoap3"
    assert robot.robot_file == ROBOTS_DIR / "hoap3" / "hoap3.xml"
    assert robot.scene_file == ROBOTS_DIR / "hoap3" / "scene.xml"
    assert robot.mj_model.nq == robot.pin_model.nq == robot.home.shape[0] == robot.rest.shape[0] == 16
    assert set(robot.arms) == set(SIDES)
    assert robot.arm("left") is robot.arms["left"]


def test_unknown_robot_lists_the_available_ones():
    with pytest.raises(RobotError, match="hoap3, hoap2, robota2") as info:
        load_robot("asimo")
    assert info.value.field == "robot"
    assert isinstance(info.value, ValueError)


def test_unknown_arm_names_the_accepted_sides():
    with pytest.raises(RobotError, match="left, right"):
        load_robot("hoap3").arm("middle")


def test_missing_mjcf_file_is_named(tmp_path):
    with pytest.raises(RobotError, match=str(tmp_path / "hoap3.xml")):
        Robot("hoap3", folder=tmp_path)


@pytest.mark.parametrize(
    "content", ["<mujoco><worldbody><body>", "not xml at all", "<mujoco><bad/></mujoco>"]
)
def test_invalid_mjcf_content_is_named(tmp_path, content):
    (tmp_path / "hoap3.xml").write_text(content)
    shutil.copy(ROBOTS_DIR / "hoap3" / "scene.xml", tmp_path / "scene.xml")
    with pytest.raises(RobotError, match="hoap3.xml") as info:
        Robot("hoap3", folder=tmp_path)
    assert info.value.field == "robot_file"


def test_missing_scene_file_is_named(tmp_path):
    shutil.copy(ROBOTS_DIR / "hoap3" / "hoap3.xml", tmp_path / "hoap3.xml")
    with pytest.raises(RobotError, match=str(tmp_path / "scene.xml")) as info:
        Robot("hoap3", folder=tmp_path)
    assert info.value.field == "scene_file"


def test_a_robot_file_without_speed_limits_is_rejected(tmp_path):
    text = (ROBOTS_DIR / "hoap3" / "hoap3.xml").read_text()
    (tmp_path / "hoap3.xml").write_text(text.replace('name="velocity_limit/l_elbow"', 'name="speed/l_elbow"'))
    shutil.copy(ROBOTS_DIR / "hoap3" / "scene.xml", tmp_path / "scene.xml")
    with pytest.raises(RobotError, match="velocity_limit/l_elbow"):
        Robot("hoap3", folder=tmp_path)


@pytest.mark.parametrize("name", ROBOTS)
def test_table_is_in_front_of_the_robot_below_the_shoulders(name):
    robot = load_robot(name)
    (xmin, xmax), (ymin, ymax) = robot.table_bounds
    assert 0.05 <= xmin < xmax and ymin < 0 < ymax
    for arm in robot.arms.values():
        assert 0.05 < arm.shoulder[2] - robot.table_height < 0.2
        rest_hand = arm.hand_position(arm.rest)
        assert 0.02 < rest_hand[2] - robot.table_height < 0.06
        assert xmin < rest_hand[0] < xmax


@pytest.mark.parametrize(("name", "side"), arms())
def test_arm_chain_attributes(name, side):
    robot = load_robot(name)
    arm = robot.arm(side)
    prefix = side[0] + "_"
    assert arm.robot == name and arm.side == side
    assert len(arm.joint_names) == 4 and all(j.startswith(prefix) for j in arm.joint_names)
    assert arm.hand_site == prefix + "hand"
    assert arm.gripper_joint == prefix + "gripper"
    assert len(arm.extra_joint_names) == {"hoap3": 1, "hoap2": 0, "robota2": 2}[name]
    model = robot.mj_model
    ranges = np.array([model.joint(j).range for j in arm.joint_names])
    np.testing.assert_array_equal(arm.lower, ranges[:, 0])
    np.testing.assert_array_equal(arm.upper, ranges[:, 1])
    speeds = [model.numeric(f"velocity_limit/{j}").data[0] for j in arm.joint_names]
    np.testing.assert_array_equal(arm.velocity_limit, speeds)
    np.testing.assert_array_equal(
        arm.torque_limit, [model.jnt_actfrcrange[model.joint(j).id, 1] for j in arm.joint_names]
    )
    assert np.all(arm.lower <= arm.rest) and np.all(arm.rest <= arm.upper)
    links = {"hoap3": 6, "hoap2": 5, "robota2": 7}[name]
    assert len(arm.link_names) == links and all(b.startswith(prefix) for b in arm.link_names)
    assert model.body(model.site(arm.hand_site).bodyid[0]).name in arm.link_names
    for array in (arm.lower, arm.upper, arm.velocity_limit, arm.torque_limit, arm.rest, arm.shoulder):
        assert array.shape == ((3,) if array is arm.shoulder else (4,)) and not array.flags.writeable


@pytest.mark.parametrize(("name", "side"), arms())
def test_hand_kinematics_match_mujoco_and_finite_differences(name, side):
    robot = load_robot(name)
    arm = robot.arm(side)
    rng = np.random.default_rng(5)
    step = 1e-6
    for q in rng.uniform(arm.lower, arm.upper, size=(20, 4)):
        position, jacobian = arm.forward(q)
        mj_position, mj_jacobian = mujoco_hand(robot, arm, q)
        np.testing.assert_allclose(position, mj_position, rtol=0, atol=1e-9)
        np.testing.assert_allclose(jacobian, mj_jacobian, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(arm.hand_position(q), position)
        np.testing.assert_array_equal(arm.hand_jacobian(q), jacobian)
        finite = np.column_stack(
            [
                (arm.hand_position(q + step * e) - arm.hand_position(q - step * e)) / (2 * step)
                for e in np.eye(4)
            ]
        )
        np.testing.assert_allclose(jacobian, finite, rtol=0, atol=1e-8)


def test_forward_returns_copies():
    arm = load_robot("hoap3").arm("left")
    position, jacobian = arm.forward(arm.rest)
    arm.forward(np.zeros(4))
    np.testing.assert_array_equal(position, arm.hand_position(arm.rest))
    np.testing.assert_array_equal(jacobian, arm.hand_jacobian(arm.rest))


def test_hoap3_zero_pose_stretches_both_arms_forward():
    robot = load_robot("hoap3")
    for side, y in (("left", 0.111), ("right", -0.111)):
        arm = robot.arm(side)
        np.testing.assert_allclose(
            arm.hand_position(np.zeros(4)), arm.shoulder + [0.111 + 0.171, 0, 0], atol=1e-12
        )
        np.testing.assert_allclose(arm.shoulder, [-0.035, y, 0.43], atol=1e-12)


def test_arms_mirror_each_other():
    for name in ROBOTS:
        robot = load_robot(name)
        left, right = robot.arm("left"), robot.arm("right")
        rng = np.random.default_rng(6)
        sign = {"robota2": np.ones(4)}.get(name, np.array([1.0, -1.0, -1.0, 1.0]))
        for q in rng.uniform(left.lower, left.upper, size=(10, 4)):
            q_right = np.clip(sign * q, right.lower, right.upper)
            q_left = sign * q_right
            mirrored = right.hand_position(q_right) * [1, -1, 1]
            np.testing.assert_allclose(left.hand_position(q_left), mirrored, rtol=0, atol=1e-9)


def test_wrong_joint_vector_shape_is_rejected():
    arm = load_robot("hoap3").arm("right")
    with pytest.raises(RobotError, match=r"shape \(4,\)"):
        arm.hand_position(np.zeros(5))
