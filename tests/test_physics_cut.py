"""The arm's physics model (the other limbs welded) plays trajectories as the whole world does (4.6, 5.3).

Measured on the box task with the obstacle (HOAP-3, right arm), trajectories of the DS under the initial
speed profile and under uniform draws of it, from several starts, many of them hitting the box, the obstacle
or the table: while the arm touches none of the welded limbs, the joint angles agree to about 1e-5 rad and
the hand to about 1e-5 m (bounds below: 5e-4 rad, 2e-4 m) up to the first contact with the scene, whose
step and geoms are the same, and so are ``collided`` and ``collided_with`` over the whole trajectory. After
a contact the arm pushing or sliding on the object drifts apart (measured up to 0.06 rad on a Taguchi
batch, where the whole world itself moves by up to 0.12 rad when its start is nudged by 1e-5 rad). Where the
arm pushes its own head or other arm (skipped here), those give way under their soft servos in the world
and stand rigid in the cut model. A swing of every robot's either arm agrees to 2.3e-4 rad (Robota II) or
1e-5 rad (HOAP-2, HOAP-3) up to its first contact.
"""

import copy

import mujoco
import numpy as np
import pytest

from studio.arm.ds_model import fit_ds_model
from studio.arm.rollout import relearning_problem
from studio.exceptions import RobotError
from studio.learn.dynamics import ModulatedDS
from studio.sim.arm_physics import _cut
from studio.sim.scene import Scene, arm_bodies
from studio.sim.world import World
from studio.tasks.box import default_scene, demonstrate, start_line

ROBOT, ARM = "hoap3", "right"
JOINT_TOLERANCE, HAND_TOLERANCE = 5e-4, 2e-4


@pytest.fixture(scope="module")
def problem():
    model = fit_ds_model(demonstrate(ROBOT, ARM, count=6, seed=1))
    scene = default_scene(ROBOT, ARM)
    box_only = Scene(tuple(o for o in scene if o.kind == "box"))
    starts = start_line(ROBOT, ARM, count=23)
    return [relearning_problem(ROBOT, ARM, s, start=q, model=model, physics=True)
            for s in (scene, box_only) for q in starts[::11]]  # fmt: skip


def _paths(problem, count: int, seed: int) -> list[np.ndarray]:
    """The free DS paths (S+1, n) of the initial profile, of draws near it (a tenth of the bounds' range)
    and of uniform draws, ``count`` in all."""
    low, high = problem.bounds()
    rng = np.random.default_rng(seed)
    rows = rng.uniform(low, high, (count, len(low)))
    near = count // 2
    rows[:near] = np.clip(problem.initial_parameters() + rng.normal(0, 0.1, (near, len(low))) * (high - low),
                          low, high)  # fmt: skip
    rows[0] = problem.initial_parameters()
    s = problem.setup
    ds = ModulatedDS(problem.policy.profile(rows), s.model.dt, tau=problem.tau, lower=s.arm.lower,
                     upper=s.arm.upper)  # fmt: skip
    free = ds.run(ds.initial_state(np.tile(problem.start, (count, 1))), problem.goal, problem.n_steps)
    return [free.position[:, i] for i in range(count)]


def _touches_welded(world: World, joints: np.ndarray, cut: mujoco.MjModel) -> bool:
    """Whether the arm at the sampled ``joints`` (T, n) comes within 5 mm of a welded limb's geom."""
    m = copy.copy(world.model)
    d = mujoco.MjData(m)
    welded = [
        j for j in range(m.njnt) if mujoco.mj_name2id(cut, mujoco.mjtObj.mjOBJ_JOINT, m.joint(j).name) < 0
    ]
    limb = np.zeros(m.nbody, bool)
    for b in range(1, m.nbody):
        limb[b] = limb[m.body_parentid[b]] or b in m.jnt_bodyid[welded]
    arm = np.isin(m.geom_bodyid, arm_bodies(m, world.arm.joint_names[0]))
    m.geom_margin[arm] = 0.005
    for q in joints:
        d.qpos[world._qpos] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        for g1, g2 in d.contact.geom[: d.ncon]:
            if (arm[g1] and limb[m.geom_bodyid[g2]]) or (arm[g2] and limb[m.geom_bodyid[g1]]):
                return True
    return False


def test_the_cut_model_plays_as_the_whole_world(problem) -> None:
    compared = {"free": 0, "contact": 0, "welded": 0}
    for p in problem:
        world, dt = p.setup.world, p.setup.model.dt
        paths = _paths(p, 10, seed=4)
        world.reset()
        cut = world.playback_batch(paths, dt)
        for q, c in zip(paths, cut, strict=True):
            world.reset()
            full = world.playback(q, dt)
            if _touches_welded(world, full.joint_angles, world._physics.model):
                compared["welded"] += 1
                continue
            assert c.collided == full.collided and c.collided_with == full.collided_with
            end = len(q) if not full.contacts else round(full.contacts[0][0] / dt)
            if full.contacts:
                assert c.contacts[0] == full.contacts[0]
            joints = np.abs(c.joint_angles[:end] - full.joint_angles[:end]).max()
            hand = np.linalg.norm(c.hand_path[:end] - full.hand_path[:end], axis=1).max()
            assert joints < JOINT_TOLERANCE and hand < HAND_TOLERANCE
            compared["contact" if full.contacts else "free"] += 1
    assert compared["free"] >= 3 and compared["contact"] >= 10


def test_the_cut_model_keeps_the_arm_and_what_it_touches(problem) -> None:
    world = problem[0].setup.world
    world.playback_batch(_paths(problem[0], 1, seed=0), problem[0].setup.model.dt)
    full, cut = world.model, world._physics.model
    assert cut.nv < full.nv and cut.nu < full.nu
    np.testing.assert_allclose(cut.body_subtreemass[0], full.body_subtreemass[0], rtol=1e-12)
    names = {full.geom(g).name for g in range(full.ngeom) if full.geom_contype[g] or full.geom_conaffinity[g]}
    assert names == {cut.geom(g).name for g in range(cut.ngeom)}
    for name in world.arm.joint_names:
        assert cut.joint(name).id >= 0
    kept = world._physics._ctrl
    assert [cut.actuator(a).name for a in range(cut.nu)] == [full.actuator(int(a)).name for a in kept]


@pytest.mark.parametrize("robot", ["hoap3", "hoap2", "robota2"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_every_robot_and_arm_plays_a_swing_as_the_whole_world(robot: str, side: str) -> None:
    world = World(robot, side, default_scene(robot, side))
    lower, upper = np.asarray(world.arm.lower), np.asarray(world.arm.upper)
    swing = np.sin(2 * np.pi * np.linspace(0, 1, 151))[:, None] * np.array([1, 0.5, -0.7, 0.4])
    q = np.clip((lower + upper) / 2 + 0.3 * (upper - lower) * swing, lower, upper)
    world.reset()
    cut = world.playback_batch([q], 0.01)[0]
    world.reset()
    full = world.playback(q, 0.01)
    assert world._physics.model.nv < world.model.nv / 2
    assert cut.collided_with == full.collided_with and cut.contacts[:1] == full.contacts[:1]
    end = round(full.contacts[0][0] / 0.01) if full.contacts else len(q)
    np.testing.assert_allclose(cut.joint_angles[:end], full.joint_angles[:end], rtol=0, atol=1e-3)
    np.testing.assert_allclose(cut.hand_path[:end], full.hand_path[:end], rtol=0, atol=5e-4)


def test_a_floating_base_is_refused() -> None:
    spec = mujoco.MjSpec.from_string(
        '<mujoco><worldbody><body name="base"><freejoint/><geom size="0.1"/>'
        '<body name="upper"><joint name="shoulder"/><geom size="0.05"/></body></body></worldbody></mujoco>'
    )
    with pytest.raises(RobotError, match="fixed base"):
        _cut(spec, "shoulder")
