"""The fast rollout paths give what stepping one by one gives (to 1e-12): the batched DS loop, the
joint-space sweep, the restricted collision masks (4.3-4.11, 4.6)."""

import copy

import mujoco
import numpy as np
import pytest

from studio.arm.ds_model import fit_ds_model
from studio.arm.path import roll
from studio.arm.rollout import relearning_problem
from studio.learn.dynamics import Context, DSState, ModulatedDS, integrate
from studio.sim.arm_collision import CONTACT_MARGIN
from studio.sim.scene import arm_bodies, robot_collision_geoms
from studio.tasks.box import default_scene, demonstrate, start_line

ROBOT, ARM = "hoap3", "right"
LOWER, UPPER = np.array([-1.5, -1.6, -1.0, -2.0]), np.array([1.5, 0.2, 1.0, 0.0])


class Stepwise:
    """A DS seen only through ``step``: :func:`roll` then takes its step-by-step path."""

    def __init__(self, inner: ModulatedDS) -> None:
        self.inner, self.dt = inner, inner.dt

    def step(self, state: DSState, context: Context) -> DSState:
        return self.inner.step(state, context)


@pytest.fixture(scope="module")
def model():
    return fit_ds_model(demonstrate(ROBOT, ARM, count=6, seed=1))


@pytest.mark.parametrize("gamma", ["v1", "v2"])
@pytest.mark.parametrize("shape", [(4,), (1, 4), (7, 4)])
@pytest.mark.parametrize("limited", [True, False])
def test_run_equals_stepping_to_1e_12(gamma: str, shape: tuple[int, ...], limited: bool) -> None:
    rng = np.random.default_rng(3)
    modulation = rng.normal(0.0, 0.8, (120, *shape))
    limits = (LOWER, UPPER) if limited else (None, None)
    ds = ModulatedDS(modulation, 0.01, gamma=gamma, tau=70.0, lower=limits[0], upper=limits[1])
    state = ds.initial_state(rng.uniform(LOWER, UPPER, shape), rng.normal(0.0, 0.1, shape))
    goal = rng.uniform(LOWER, UPPER)
    stepped = integrate(ds, state, Context(goal), 200)  # the profile ends at step 120, the DS runs on
    run = ds.run(state, goal, 200)
    for name in ("t", "gamma", "blocked"):
        np.testing.assert_array_equal(getattr(run, name), getattr(stepped, name), err_msg=name)
    for name in ("position", "velocity"):
        np.testing.assert_allclose(getattr(run, name), getattr(stepped, name), 0, 1e-12, err_msg=name)


@pytest.mark.parametrize("shape", [(4,), (3, 4)])
def test_run_from_near_or_outside_the_limits_equals_stepping(shape: tuple[int, ...]) -> None:
    ds = ModulatedDS(np.full((50, 4), 0.3), lower=LOWER, upper=UPPER)
    near = LOWER + np.array([0.003, 0.5, 0.997, 0.01]) * (UPPER - LOWER)  # factor L from ~0 to 1
    for start in (near, UPPER + 1e-9):
        state = ds.initial_state(np.broadcast_to(start, shape))
        run, stepped = ds.run(state, np.zeros(4), 80), integrate(ds, state, Context(np.zeros(4)), 80)
        np.testing.assert_allclose(run.position, stepped.position, rtol=0, atol=1e-12)
        np.testing.assert_allclose(run.velocity, stepped.velocity, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run.velocity[1], 0.0)  # outside the limits L = 0: the first step stays


@pytest.mark.parametrize(("space", "check_every"), [("joint", 1), ("joint", 3), ("cartesian", 1)])
def test_the_free_roll_equals_the_step_by_step_roll(model, space: str, check_every: int) -> None:
    scene = default_scene(ROBOT, ARM)
    verdicts = []
    for q0 in start_line(ROBOT, ARM, count=23)[:: 3 if space == "joint" else 5]:
        problem = relearning_problem(
            ROBOT, ARM, scene, start=q0, model=model, space=space, check_every=check_every
        )
        s = problem.setup
        low, high = problem.bounds()
        rows = np.vstack(
            [problem.initial_parameters(), np.random.default_rng(0).uniform(low, high, (5, len(low)))]
        )
        profile = problem.policy.profile(rows)  # (T, 6, d): the plain DS and five random profiles
        limits = (s.arm.lower, s.arm.upper) if space == "joint" else (None, None)
        ds = ModulatedDS(profile, s.model.dt, tau=problem.tau, lower=limits[0], upper=limits[1])
        state = ds.initial_state(np.tile(problem.start, (len(rows), 1)))
        paths = [
            roll(dynamics, state, Context(problem.goal.copy()), problem.n_steps, s.arm, s.collision,
                 joints0=np.tile(s.start_joints, (len(rows), 1)), cartesian=space == "cartesian",
                 check_every=check_every)
            for dynamics in (ds, Stepwise(ds))
        ]  # fmt: skip
        fast, slow = paths
        for name in ("t", "collided"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
        for name in ("position", "velocity", "joint_angles", "hand_path"):
            np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), 0, 1e-12, err_msg=name)
        assert fast.contact == slow.contact
        verdicts.extend(fast.collided.tolist())
    assert 0 < sum(verdicts) < len(verdicts)  # both outcomes are compared


def test_restricted_masks_find_the_contacts_of_the_full_model(model) -> None:
    problem = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), model=model)
    world, collision = problem.setup.world, problem.setup.collision
    m = copy.deepcopy(world.model)  # the model as the world has it, every collision pair enabled
    d = mujoco.MjData(m)
    d.qpos[: len(world.robot.home)] = world.robot.home
    d.mocap_pos[:] = collision.data.mocap_pos
    collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    arm = collides & np.isin(m.geom_bodyid, arm_bodies(m, world.arm.joint_names[0]))
    robot_roots = m.body_rootid[m.geom_bodyid[robot_collision_geoms(m)]]
    touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], robot_roots)
    m.geom_margin[arm] = CONTACT_MARGIN
    qpos = m.jnt_qposadr[[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in world.arm.joint_names]]
    rng = np.random.default_rng(5)
    found = 0
    for q in rng.uniform(world.arm.lower, world.arm.upper, (400, len(qpos))):
        d.qpos[qpos] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        expected = None
        for g1, g2 in d.contact.geom[: d.ncon]:
            pair = next(((a, o) for a, o in ((g1, g2), (g2, g1)) if arm[a] and touchable[o]), None)
            if pair is not None:
                expected = "/".join(
                    mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g)) or "?" for g in pair
                )
                break
        assert collision.contact_at(q) == expected
        found += expected is not None
    assert found >= 20


def _stepwise_playback(world, joints: np.ndarray, dt: float) -> tuple:
    """World.playback as one mj_step at a time, reading the contacts after every step: the reference."""
    m, d = world.model, world.data
    world.set_joint_positions(joints[0])
    actuators = [
        next(
            a
            for a in range(m.nu)
            if m.actuator_trnid[a, 0] == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        )
        for n in world.arm.joint_names
    ]
    qpos = m.jnt_qposadr[[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in world.arm.joint_names]]
    collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    arm = collides & np.isin(m.geom_bodyid, arm_bodies(m, world.arm.joint_names[0]))
    touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], m.body_rootid[m.jnt_bodyid])
    times = np.arange(len(joints)) * dt
    n_physics = round(times[-1] / 0.002)
    ctrl = np.column_stack([np.interp(np.arange(1, n_physics + 1) * 0.002, times, c) for c in joints.T])
    samples = set(np.round(times / 0.002).astype(int).tolist())
    hand, angles, onsets, touching = [world.hand_position()], [d.qpos[qpos].copy()], [], set()
    for i in range(1, n_physics + 1):
        d.ctrl[actuators] = ctrl[i - 1]
        mujoco.mj_step(m, d)
        hits = {
            tuple(sorted((int(g1), int(g2))))
            for g1, g2 in d.contact.geom[: d.ncon]
            if (arm[g1] and touchable[g2]) or (arm[g2] and touchable[g1])
        }
        for pair in sorted(hits - touching):
            mine, other = pair if arm[pair[0]] else pair[::-1]
            onsets.append((i * 0.002, m.geom(mine).name, m.geom(other).name))
        touching = hits
        if i in samples:
            hand.append(world.hand_position())
            angles.append(d.qpos[qpos].copy())
    return np.array(angles), np.array(hand), onsets, d.qpos.copy(), d.qvel.copy()


def test_playback_in_one_rollout_equals_stepping_mj_step(model) -> None:
    scene = default_scene(ROBOT, ARM)
    collided = []
    for q0 in start_line(ROBOT, ARM, count=23)[::4]:
        problem = relearning_problem(ROBOT, ARM, scene, start=q0, model=model)
        world = problem.setup.world
        low, high = problem.bounds()
        for theta in (problem.initial_parameters(), np.random.default_rng(1).uniform(low, high)):
            joints = problem.rollout(theta, np.random.default_rng(0)).info["joint_angles"]
            world.reset()
            played = world.playback(joints, 0.01)
            after = world.data.qpos.copy(), world.data.qvel.copy()
            world.reset()
            angles, hand, onsets, qpos, qvel = _stepwise_playback(world, joints, 0.01)
            np.testing.assert_array_equal(played.joint_angles, angles)
            np.testing.assert_array_equal(played.hand_path, hand)
            assert played.contacts == onsets
            np.testing.assert_array_equal(after[0], qpos)  # the world is left where stepping leaves it
            np.testing.assert_array_equal(after[1], qvel)
            collided.append(played.collided)
    assert 0 < sum(collided) < len(collided)  # both outcomes are compared


def test_the_cut_collision_model_puts_the_hand_where_the_world_does(model) -> None:
    problem = relearning_problem(ROBOT, ARM, default_scene(ROBOT, ARM), model=model)
    world, collision = problem.setup.world, problem.setup.collision
    assert collision.model.nbody < world.model.nbody and collision.model.ngeom < world.model.ngeom
    for q in np.random.default_rng(2).uniform(world.arm.lower, world.arm.upper, (50, len(world.arm.lower))):
        world.set_joint_positions(q)
        np.testing.assert_allclose(collision.place(q), world.hand_position(), rtol=0, atol=1e-12)
