"""The kinesthetic-teaching world: drag, limits, obstacles, grab, recording, playback, bad input."""

import mujoco
import numpy as np
import pytest

from studio.exceptions import InvalidInput, SceneError
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import TIMESTEP, World


@pytest.fixture(scope="module")
def world():
    return World("hoap3", "right")


@pytest.fixture
def at_rest(world):
    world.reset()
    world.set_joint_positions(world.arm.rest)
    world.step(0.3)
    return world


def test_model_runs_at_500_hz(world):
    assert world.model.opt.timestep == TIMESTEP == 0.002


def test_dragging_the_target_10_cm_moves_the_hand_there(at_rest):
    start = at_rest.hand_position()
    target = start + [0.0, 0.0, 0.10]
    at_rest.set_target(target)
    at_rest.step(1.0)
    assert np.linalg.norm(at_rest.hand_position() - target) < 0.01
    assert np.linalg.norm(at_rest.hand_position() - start) > 0.09


def test_target_beyond_reach_leaves_the_arm_stretched_toward_it(at_rest):
    arm = at_rest.arm
    far = arm.shoulder + [1.0, 0.0, 0.0]
    start = np.linalg.norm(at_rest.hand_position() - far)
    at_rest.set_target(far)
    at_rest.step(1.5)
    hand, q = at_rest.hand_position(), at_rest.joint_positions()
    assert np.all(np.isfinite(hand)) and np.all(np.isfinite(q))
    assert np.linalg.norm(hand - far) < start - 0.03
    reach = np.linalg.norm(arm.hand_position(np.zeros(4)) - arm.shoulder)  # zero pose: arm straight
    assert np.linalg.norm(hand - arm.shoulder) > 0.98 * reach
    assert abs(q[3] - arm.upper[3]) < 0.05  # elbow straight, at its limit


def test_joint_and_speed_limits_hold_in_a_recording(world):
    world.reset()
    world.start_recording()
    for target in (
        [0.25, 0.3, 0.45],
        [0.0, -0.5, 0.43],
        [0.2, -0.1, 0.8],
        [0.15, -0.2, 0.42],
        [0.3, 0.0, 0.5],
    ):
        world.set_target(target)  # several far out of reach or behind joint limits
        world.step(0.6)
    demo = world.stop_recording()
    arm = world.arm
    demo.check_limits(arm.lower, arm.upper, arm.velocity_limit)
    assert np.max(np.abs(demo.joint_velocities)) > 0.5 * arm.velocity_limit.min()  # it did move fast


def test_obstacle_between_hand_and_target_stops_the_hand():
    wall = SceneObject("wall", "obstacle", [0.195, -0.094, 0.0], [0.10, 0.02, 0.08])
    world = World("hoap3", "right", Scene((wall,)))
    world.set_joint_positions(world.arm.rest)
    world.step(0.3)
    start = world.hand_position()
    target = start + [0.0, 0.10, 0.0]
    world.set_target(target)
    world.step(1.5)
    hand = world.hand_position()
    assert np.linalg.norm(hand - target) > wall.size[1] / 2
    assert hand[1] < world.scene["wall"].position[1] - wall.size[1] / 2  # still on the near side
    assert any("wall" in other for _, other in world.arm_contacts())


def test_recording_is_at_100_hz(at_rest):
    at_rest.start_recording()
    at_rest.set_gripper(True)
    at_rest.step(2.0)
    demo = at_rest.stop_recording(meta={"note": "test"})
    assert len(demo.t) == 201 and demo.t[0] == 0.0
    np.testing.assert_allclose(np.diff(demo.t), 0.01, atol=1e-12)
    assert demo.joint_names == at_rest.arm.joint_names and demo.robot == "hoap3" and demo.arm == "right"
    assert demo.meta["rate_hz"] == 100.0 and demo.meta["note"] == "test"
    assert demo.gripper[0] == 0.0 and np.all(demo.gripper[1:] == 1.0)
    np.testing.assert_allclose(demo.hand_path[-1], at_rest.hand_position(), atol=1e-12)
    with pytest.raises(InvalidInput, match="^recording:"):
        at_rest.stop_recording()


def test_gripper_command_drives_the_gripper(at_rest):
    joint = mujoco.mj_name2id(at_rest.model, mujoco.mjtObj.mjOBJ_JOINT, at_rest.arm.gripper_joint)
    address = at_rest.model.jnt_qposadr[joint]
    at_rest.set_gripper(True)
    at_rest.step(0.5)
    closed = at_rest.data.qpos[address]
    at_rest.set_gripper(False)
    at_rest.step(0.5)
    assert closed - at_rest.data.qpos[address] > 1.0  # right hand: open at the lower limit


def test_grab_pulls_the_grabbed_link_toward_the_target(at_rest):
    body = mujoco.mj_name2id(at_rest.model, mujoco.mjtObj.mjOBJ_BODY, "r_forearm")
    point = at_rest.data.xpos[body].copy()
    at_rest.grab("r_forearm", point)
    target = point + [0.0, -0.05, 0.05]
    at_rest.set_target(target)
    at_rest.step(1.0)
    mujoco.mj_kinematics(at_rest.model, at_rest.data)
    assert np.linalg.norm(at_rest.data.xpos[body] - target) < 0.5 * np.linalg.norm(point - target)
    at_rest.release()
    held = at_rest.hand_position()
    at_rest.step(0.5)
    assert np.linalg.norm(at_rest.hand_position() - held) < 0.01  # after release the arm holds its pose
    with pytest.raises(InvalidInput, match="^body_name:"):
        at_rest.grab("chest", point)


def test_objects_move_by_mocap_and_are_recorded():
    world = World(
        "hoap3", "right", Scene((SceneObject("box", "box", [0.2, -0.15, 0.0], [0.12, 0.12, 0.03]),))
    )
    world.start_recording()
    world.step(0.1)
    world.set_object_position("box", [0.25, -0.1, 0.7])
    world.step(0.1)
    demo = world.stop_recording()
    np.testing.assert_allclose(demo.objects["box"][0], [0.2, -0.15, world.robot.table_height + 0.015])
    np.testing.assert_allclose(demo.objects["box"][-1], [0.25, -0.1, world.robot.table_height + 0.015])
    np.testing.assert_allclose(world.body_poses()["object_box"][0], demo.objects["box"][-1])
    with pytest.raises(SceneError, match="off the table"):
        world.set_object_position("box", [0.7, 0.0, 0.0])
    with pytest.raises(InvalidInput, match="^name:"):
        world.set_object_position("cup", [0.2, 0.0, 0.0])


def _sweep(world):
    arm = world.arm
    a = arm.rest + [-0.4, -0.3, 0.0, 0.3]
    b = np.clip(arm.rest + [-0.4, 0.45, 0.0, 0.3], arm.lower, arm.upper)
    return np.linspace(a, b, 100), arm.hand_position(np.mean([a, b], axis=0))


def test_playback_tracks_a_free_trajectory(world):
    trajectory, _ = _sweep(world)
    result = world.playback(trajectory, 0.01)
    assert not result.collided and result.contacts == [] and result.collided_with == ()
    assert result.hand_path.shape == (100, 3) and result.joint_angles.shape == (100, 4)
    np.testing.assert_allclose(result.t, np.arange(100) * 0.01)
    assert np.linalg.norm(result.hand_path[-1] - world.arm.hand_position(trajectory[-1])) < 0.01


def test_playback_detects_an_obstacle_on_the_path(world):
    trajectory, middle = _sweep(world)
    wall = SceneObject("wall", "obstacle", [middle[0], middle[1], 0.0], [0.06, 0.02, 0.10])
    result = World("hoap3", "right", Scene((wall,))).playback(trajectory, 0.01)
    assert result.collided and result.collided_with == ("wall",)
    t, arm_geom, other = result.contacts[0]
    assert 0.0 < t < 0.99 and arm_geom.startswith("r_") and other.startswith("object_wall")


@pytest.mark.parametrize("target", [[np.nan, 0.0, 0.4], [0.2, np.inf, 0.4], [0.2, 0.1], "up"])
def test_bad_targets_are_rejected(world, target):
    world.reset()
    before = world.hand_position()
    with pytest.raises(InvalidInput, match="^target:"):
        world.set_target(target)
    world.step(0.1)
    assert np.all(np.isfinite(world.joint_positions()))
    assert np.linalg.norm(world.hand_position() - before) < 0.02


def test_bad_inputs_name_their_field(world):
    with pytest.raises(InvalidInput, match="^duration:"):
        world.step(np.nan)
    with pytest.raises(InvalidInput, match="^q:"):
        world.set_joint_positions([5.0, 0.0, 0.0, 0.0])
    with pytest.raises(InvalidInput, match="^joint_trajectory:"):
        world.playback(np.zeros((10, 3)), 0.01)
    with pytest.raises(InvalidInput, match="^joint_trajectory:"):
        world.playback(np.full((10, 4), 3.0), 0.01)
    with pytest.raises(InvalidInput, match="^dt:"):
        world.playback(np.zeros((10, 4)) - 0.1, 0.0)


def test_objects_overlapping_the_robot_or_off_the_table_are_rejected():
    # Standing on the table under the right arm, as tall as the arm's height at home.
    under_arm = SceneObject("tall", "obstacle", [0.2, -0.111, 0.0], [0.06, 0.06, 0.15])
    with pytest.raises(SceneError, match=r"object 'tall' overlaps the robot's right "):
        World("hoap3", "right", Scene((under_arm,)))
    off = SceneObject("far", "obstacle", [0.55, 0.0, 0.0], [0.06, 0.06, 0.06])
    with pytest.raises(SceneError, match=r"object 'far' footprint .* off the table top"):
        World("hoap3", "right", Scene((off,)))


def test_unknown_robot_or_arm():
    with pytest.raises(InvalidInput, match="available robots"):
        World("nao")
    with pytest.raises(InvalidInput, match="accepted sides"):
        World("hoap3", "middle")


def test_rearrange_moves_the_objects_like_a_new_world_and_refuses_an_overlap() -> None:
    from studio.tasks.box import default_scene

    scene = default_scene("hoap3", "right")
    moved = scene.moved("obstacle", scene["obstacle"].position + [0.0, -0.02, 0.0])
    world = World("hoap3", "right", scene)
    world.rearrange(moved)
    fresh = World("hoap3", "right", moved)
    assert np.array_equal(world.data.mocap_pos, fresh.data.mocap_pos)
    assert np.array_equal(world.joint_positions(), fresh.joint_positions())
    before = world.data.mocap_pos.copy()
    overlapping = scene.moved("obstacle", [0.2, -0.111, 0.0])  # Under the arm stretched forward at home.
    with pytest.raises(SceneError, match="overlaps the robot"):
        world.rearrange(overlapping)
    assert np.array_equal(world.data.mocap_pos, before) and world.scene == place(moved, world.robot)
    with pytest.raises(InvalidInput, match="names, kinds and sizes"):
        world.rearrange(scene.without("obstacle"))
