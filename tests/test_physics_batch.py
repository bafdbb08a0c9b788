"""A physics Taguchi batch (``physics=True``): each trial played alone from the same world state, in one
rollout call, in any number of threads; the contact sensors of the playback (4.6, 4.7)."""

import mujoco
import numpy as np
import pytest

from studio.arm.ds_model import fit_ds_model
from studio.arm.rollout import relearning_problem
from studio.exceptions import RobotError
from studio.sim.arm_physics import ArmPhysics
from studio.sim.playback import add_sensors
from studio.sim.scene import Scene
from studio.tasks.box import default_scene, demonstrate

ROBOT, ARM = "hoap3", "right"


@pytest.fixture(scope="module")
def problem():
    model = fit_ds_model(demonstrate(ROBOT, ARM, count=6, seed=1))
    box_only = Scene(tuple(o for o in default_scene(ROBOT, ARM) if o.kind == "box"))
    return relearning_problem(ROBOT, ARM, box_only, model=model, physics=True)


def _rows(problem, count: int) -> np.ndarray:
    low, high = problem.bounds()
    rows = np.random.default_rng(5).uniform(low, high, (count, len(low)))
    rows[0] = problem.initial_parameters()
    return rows


def _same(a, b) -> None:
    assert [r.reward for r in a] == [r.reward for r in b]
    assert [r.info["contact"] for r in a] == [r.info["contact"] for r in b]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.trajectory, y.trajectory)


def test_a_trial_does_not_depend_on_the_trials_played_before_it(problem) -> None:
    rows = _rows(problem, 8)
    first = problem.rollout_batch(rows, np.random.default_rng(0))
    _same(problem.rollout_batch(rows, np.random.default_rng(0)), first)  # the same batch again
    _same(problem.rollout_batch(rows[::-1], np.random.default_rng(0)), first[::-1])
    _same([problem.rollout(rows[3], np.random.default_rng(0))], first[3:4])
    assert 0 < sum(r.info["collided"] for r in first) < len(first)  # both outcomes are compared


def test_threads_give_the_same_playbacks(problem) -> None:
    world, dt = problem.setup.world, problem.setup.model.dt
    rows = _rows(problem, 6)
    paths = [r.info["joint_angles"] for r in problem.rollout_batch(rows, np.random.default_rng(0))]
    lengths = [paths[0], paths[1][:250], paths[2], paths[3][:250], paths[4]]  # two lengths: two calls
    played = {}
    for threads in (1, 3):
        physics = ArmPhysics(
            world.spec, world.model, world.arm, world.robot.home, list(world._mocap), threads
        )
        played[threads] = physics.play(world.data, lengths, dt)
    for a, b in zip(played[1], played[3], strict=True):
        np.testing.assert_array_equal(a.joint_angles, b.joint_angles)
        np.testing.assert_array_equal(a.hand_path, b.hand_path)
        assert a.contacts == b.contacts and a.collided_with == b.collided_with
    assert [len(p.t) for p in played[1]] == [len(q) for q in lengths]


def test_the_contact_sensors_need_the_geoms_named() -> None:
    xml = (
        '<mujoco><worldbody><body name="upper"><joint name="shoulder"/><geom size="0.05"/>'
        '<site name="hand"/></body><body name="table"><geom name="top" size="0.1"/></body>'
        "</worldbody></mujoco>"
    )
    spec = mujoco.MjSpec.from_string(xml)
    with pytest.raises(RobotError, match="need names"):
        add_sensors(spec, spec.copy().compile(), "shoulder", "hand")
    named = mujoco.MjSpec.from_string(xml.replace('<geom size="0.05"/>', '<geom name="arm" size="0.05"/>'))
    add_sensors(named, named.copy().compile(), "shoulder", "hand")
    assert [s.name for s in named.sensors] == ["hand_position", "contact_arm_top"]
