"""The models of robots/: MuJoCo and Pinocchio agree, HOAP-3 matches its DH table, scenes step cleanly."""

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from studio.sim.robot import ROBOTS, ROBOTS_DIR, load_robot

TOL = 1e-9
N_CONFIGURATIONS = 50
MODEL_FILES = ("README.md", "LICENSE", "CHANGELOG.md", "scene.xml")
SCENES = sorted(ROBOTS_DIR.glob("*/scene*.xml"))


def random_configurations(model: mujoco.MjModel, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1], size=(N_CONFIGURATIONS, model.nq))


@pytest.fixture(scope="module", params=ROBOTS)
def models(request):
    robot = load_robot(request.param)
    mj_model = mujoco.MjModel.from_xml_path(str(robot.robot_file))
    return robot, mj_model, robot.pin_model


def test_every_robot_folder_has_the_menagerie_files():
    folders = sorted(p.name for p in ROBOTS_DIR.iterdir() if p.is_dir())
    assert folders == sorted(ROBOTS)
    for name in ROBOTS:
        for file in (f"{name}.xml", *MODEL_FILES):
            assert (ROBOTS_DIR / name / file).is_file(), f"robots/{name}/{file} is missing"


def test_models_are_made_of_revolute_joints_in_the_same_order(models):
    robot, mj_model, pin_model = models
    assert mj_model.nq == mj_model.nv == pin_model.nq == pin_model.nv
    assert set(mj_model.jnt_type.tolist()) == {int(mujoco.mjtJoint.mjJNT_HINGE)}
    assert tuple(pin_model.names[1:]) == robot.joint_names
    assert mj_model.nu == mj_model.njnt
    for i in range(mj_model.nu):
        assert mj_model.actuator(i).name == mj_model.joint(mj_model.actuator_trnid[i, 0]).name


def test_every_body_has_a_positive_mass_and_a_valid_inertia(models):
    _, mj_model, pin_model = models
    assert np.all(mj_model.body_mass[1:] > 0)
    for inertia in pin_model.inertias[1:]:
        assert inertia.mass > 0
        assert np.all(np.linalg.eigvalsh(inertia.inertia) > 0)


def test_site_and_body_poses_and_site_jacobians_agree(models):
    _, mj_model, pin_model = models
    mj_data, pin_data = mujoco.MjData(mj_model), pin_model.createData()
    sites = [mj_model.site(i).name for i in range(mj_model.nsite)]
    bodies = [mj_model.body(i).name for i in range(1, mj_model.nbody)]
    jac = np.zeros((6, mj_model.nv))
    worst = 0.0
    for q in random_configurations(mj_model, seed=1):
        mj_data.qpos[:] = q
        mujoco.mj_forward(mj_model, mj_data)
        pin.computeJointJacobians(pin_model, pin_data, q)
        pin.updateFramePlacements(pin_model, pin_data)
        for name in sites:
            frame = pin_model.getFrameId(name)
            placement = pin_data.oMf[frame]
            site = mj_data.site(name)
            worst = max(worst, np.abs(placement.translation - site.xpos).max())
            worst = max(worst, np.abs(placement.rotation - site.xmat.reshape(3, 3)).max())
            mujoco.mj_jacSite(mj_model, mj_data, jac[:3], jac[3:], site.id)
            pin_jac = pin.getFrameJacobian(pin_model, pin_data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            worst = max(worst, np.abs(pin_jac - jac).max())
        for name in bodies:
            placement = pin_data.oMf[pin_model.getFrameId(name)]
            worst = max(worst, np.abs(placement.translation - mj_data.body(name).xpos).max())
            worst = max(worst, np.abs(placement.rotation - mj_data.body(name).xmat.reshape(3, 3)).max())
    assert worst < TOL


def test_gravity_torques_and_mass_matrix_agree(models):
    _, mj_model, pin_model = models
    mj_data, pin_data = mujoco.MjData(mj_model), pin_model.createData()
    mass = np.zeros((mj_model.nv, mj_model.nv))
    for q in random_configurations(mj_model, seed=2):
        mj_data.qpos[:] = q
        mj_data.qvel[:] = 0.0
        mujoco.mj_forward(mj_model, mj_data)
        gravity = pin.computeGeneralizedGravity(pin_model, pin_data, q)
        np.testing.assert_allclose(mj_data.qfrc_bias, gravity, rtol=0, atol=TOL)
        mujoco.mj_fullM(mj_model, mj_data, mass)
        upper = pin.crba(pin_model, pin_data, q)
        np.testing.assert_allclose(mass, np.triu(upper) + np.triu(upper, 1).T, rtol=0, atol=TOL)
        assert np.linalg.eigvalsh(mass).min() > 0


def test_limits_agree(models):
    robot, mj_model, pin_model = models
    np.testing.assert_allclose(pin_model.lowerPositionLimit, mj_model.jnt_range[:, 0], rtol=0, atol=TOL)
    np.testing.assert_allclose(pin_model.upperPositionLimit, mj_model.jnt_range[:, 1], rtol=0, atol=TOL)
    np.testing.assert_allclose(pin_model.effortLimit, mj_model.jnt_actfrcrange[:, 1], rtol=0, atol=TOL)
    np.testing.assert_allclose(-pin_model.effortLimit, mj_model.jnt_actfrcrange[:, 0], rtol=0, atol=TOL)
    speeds = [mj_model.numeric(f"velocity_limit/{name}").data[0] for name in robot.joint_names]
    np.testing.assert_allclose(pin_model.velocityLimit, speeds, rtol=0, atol=TOL)
    assert np.all(np.asarray(speeds) > 0)
    np.testing.assert_allclose(mj_model.actuator_ctrlrange, mj_model.jnt_range, rtol=0, atol=TOL)


def test_keyframes_agree_and_lie_within_the_limits(models):
    robot, mj_model, pin_model = models
    assert {mj_model.key(i).name for i in range(mj_model.nkey)} == {"home", "rest"}
    pin_keys = pin_model.referenceConfigurations
    for name in ("home", "rest"):
        key = mj_model.key(name)
        np.testing.assert_allclose(pin_keys[name], key.qpos, rtol=0, atol=TOL)
        np.testing.assert_allclose(key.ctrl, key.qpos, rtol=0, atol=TOL)
        assert np.all(key.qpos >= mj_model.jnt_range[:, 0]) and np.all(key.qpos <= mj_model.jnt_range[:, 1])
    np.testing.assert_array_equal(robot.home, mj_model.key("home").qpos)
    np.testing.assert_array_equal(robot.rest, mj_model.key("rest").qpos)


def _modified_dh(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Craig's modified DH link transform Rx(alpha) Tx(a) Rz(theta) Tz(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


# HOAP-3 arm in Craig's modified DH, (alpha_{i-1}, a_{i-1}, d_i, theta offset) per joint. The manual's table
# 6.1-2 (a PDF) was not read here: the parameters are derived from the DH frames of the mass sheet
# (hoap3_mass_properties.json, frames 2-4; frame 1 as in chili-epfl structure.xml) and robots.md's offsets:
# upper arm 0.111 m, elbow to hand 0.171 m (ARM_LINK2/ARM_LINK3 of miguelgfierro/hoap3_arm_kinematics).
HOAP3_DH = (
    (0.0, 0.0, 0.0, 0.0),
    (np.pi / 2, 0.0, 0.0, np.pi / 2),
    (np.pi / 2, 0.0, 0.111, np.pi / 2),
    (np.pi / 2, 0.0, 0.0, 0.0),
)
HOAP3_HAND_IN_FRAME4 = np.array([0.0, 0.171, 0.0, 1.0])
HOAP3_FRAME0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # z0 = shoulder-pitch axis = +y


def hoap3_dh_points(q: np.ndarray, shoulder: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and hand points of a HOAP-3 arm from the DH chain, in the chest frame at torso pitch 0."""
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = HOAP3_FRAME0, shoulder
    for (alpha, a, d, offset), angle in zip(HOAP3_DH, q, strict=True):
        transform = transform @ _modified_dh(alpha, a, d, angle + offset)
    return transform[:3, 3], (transform @ HOAP3_HAND_IN_FRAME4)[:3]


@pytest.mark.parametrize("side", ["left", "right"])
def test_hoap3_elbow_and_hand_match_the_dh_table(side):
    robot = load_robot("hoap3")
    arm = robot.arm(side)
    model = mujoco.MjModel.from_xml_path(str(robot.robot_file))
    data = mujoco.MjData(model)
    prefix = side[0]
    shoulder = np.array([-0.035, 0.111 if side == "left" else -0.111, 0.125 + 0.305])
    np.testing.assert_allclose(arm.shoulder, shoulder, rtol=0, atol=TOL)
    rng = np.random.default_rng(3)
    for _ in range(N_CONFIGURATIONS):
        q = rng.uniform(arm.lower, arm.upper)
        data.qpos[:] = robot.home
        for name, angle in zip(arm.joint_names, q, strict=True):
            data.qpos[model.joint(name).qposadr[0]] = angle
        data.qpos[model.joint(f"{prefix}_wrist_yaw").qposadr[0]] = rng.uniform(-1.5, 1.5)
        mujoco.mj_kinematics(model, data)
        elbow, hand = hoap3_dh_points(q, shoulder)
        np.testing.assert_allclose(data.body(f"{prefix}_forearm").xpos, elbow, rtol=0, atol=TOL)
        np.testing.assert_allclose(data.site(f"{prefix}_hand").xpos, hand, rtol=0, atol=TOL)


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


# jrl-umi3218/hoap3_description urdf/hoap3.urdf (BSD): joint origins (xyz, rpy) of CHEST -> SFE -> SAA ->
# SHR -> EB -> WR, every joint about its local z; CHEST is world-aligned at the torso-pitch axis. The right
# arm differs only in the shoulder's y (and in the WR frame's roll, which does not move the wrist point).
HALF_PI = np.pi / 2
JRL_ARM = (
    ((-0.035, 0.111, 0.125), (-HALF_PI, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (HALF_PI, -HALF_PI, 0.0)),
    ((0.0, -0.111, 0.0), (HALF_PI, -HALF_PI, 0.0)),
    ((0.0, 0.0, 0.0), (HALF_PI, 0.0, 0.0)),
    ((0.0, 0.0478, 0.0), (-HALF_PI, 0.0, 0.0)),
)


@pytest.mark.parametrize("side", ["left", "right"])
def test_hoap3_elbow_and_wrist_match_the_jrl_urdf_at_the_same_joint_angles(side):
    robot = load_robot("hoap3")
    model = mujoco.MjModel.from_xml_path(str(robot.robot_file))
    data = mujoco.MjData(model)
    prefix, sign = side[0], 1.0 if side == "left" else -1.0
    joints = [
        f"{prefix}_{j}" for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw")
    ]
    rng = np.random.default_rng(7)
    for _ in range(N_CONFIGURATIONS):
        q = rng.uniform(*model.jnt_range[[model.joint(j).id for j in joints]].T)
        rotation, position, origins = np.eye(3), np.array([0.0, 0.0, 0.305]), []
        for (offset, rpy), angle in zip(JRL_ARM, q, strict=True):
            mirror = np.array([1.0, sign, 1.0]) if not origins else np.ones(3)
            position = position + rotation @ (mirror * offset)
            rotation = rotation @ _rpy(*rpy) @ _rpy(0.0, 0.0, angle)
            origins.append(position)
        data.qpos[:] = 0.0
        for name, angle in zip(joints, q, strict=True):
            data.qpos[model.joint(name).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.body(f"{prefix}_forearm").xpos, origins[3], rtol=0, atol=TOL)
        np.testing.assert_allclose(data.body(f"{prefix}_wrist").xpos, origins[4], rtol=0, atol=TOL)


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: str(p.relative_to(ROBOTS_DIR)))
def test_scene_steps_one_second_under_random_controls_without_warnings(scene: Path):
    model = mujoco.MjModel.from_xml_path(str(scene))
    assert model.opt.timestep == pytest.approx(0.002)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(4)
    low, high = model.actuator_ctrlrange.T
    steps = round(1.0 / model.opt.timestep)
    for step in range(steps):
        if step % 25 == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    warnings = {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(data.warning) if w.number}
    assert warnings == {}
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.all(data.qpos >= model.jnt_range[:, 0] - 0.05) and np.all(
        data.qpos <= model.jnt_range[:, 1] + 0.05
    )
