"""The compiled sweep's shortcuts against MuJoCo's own calls (4.6): the bound test before each collision pass
skips a pass only where MuJoCo's own test finds no contact and proves boxes apart along an edge axis; the
sweep's skipping of far pairs leaves the passes of the posture-by-posture test; the kinematics of the arm's
chain alone give every robot's sweep bit for bit."""

import copy

import mujoco
import numpy as np
import pytest

from studio.sim.arm_collision import ArmCollision
from studio.sim.compiled_sweep import Bounds, CompiledSweep, kernels, leads
from studio.sim.robot import ROBOTS
from studio.sim.world import World
from studio.tasks.box import default_scene

MARGIN = 0.003
PAIR = """<mujoco><worldbody>
<body name="arm"><freejoint/><geom type="{kind}" size="{size}" margin="{margin}"/></body>
<body name="object" mocap="true"><geom type="box" size="{box}"/></body>
</worldbody></mujoco>"""


def pair(kind: str, size: str, box: str) -> tuple[mujoco.MjModel, mujoco.MjData, tuple]:
    """A moving arm geom (free joint) and a box, with the bound test's arrays of the pair."""
    m = mujoco.MjModel.from_xml_string(PAIR.format(kind=kind, size=size, box=box, margin=MARGIN))
    return m, mujoco.MjData(m), Bounds.of(m, np.array([True, False]), np.array([False, True])).arrays()


def clear_at(m: mujoco.MjModel, d: mujoco.MjData, bounds: tuple) -> tuple[bool, bool]:
    """The bound test's answer and whether MuJoCo finds a contact, with the geoms where ``d`` puts them."""
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    xpos, xmat = d.geom_xpos, d.geom_xmat
    return bool(kernels()["clear"](xpos, xmat, xpos, xmat, *bounds)), d.ncon > 0


def quaternion(axis: list[float], angle: float) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=float), angle)
    return q


@pytest.mark.parametrize(
    ("kind", "size"), [("box", "0.045 0.018 0.025"), ("capsule", "0.025 0.035"), ("box", "0.002 0.06 0.015")]
)
def test_the_bound_test_never_skips_a_contact_mujoco_finds(kind: str, size: str) -> None:
    m, d, bounds = pair(kind, size, "0.002 0.06 0.015")
    rng = np.random.default_rng(5)
    skipped = touching = 0
    for _ in range(4000):
        q = rng.normal(size=(2, 4))
        d.qpos[3:7], d.mocap_quat[0] = q / np.linalg.norm(q, axis=1, keepdims=True)
        direction = rng.normal(size=3)
        d.qpos[:3] = direction / np.linalg.norm(direction) * rng.uniform(0.0, 0.15)
        skip, contact = clear_at(m, d, bounds)
        assert not (skip and contact), d.qpos
        skipped += skip
        touching += contact
    assert touching > 1000 and skipped > 1000  # both kinds of pose, many of them grazing


def test_boxes_apart_only_along_crossed_edges_are_cleared() -> None:
    half = 0.02
    m, d, bounds = pair("box", f"{half} {half} {half}", f"{half} {half} {half}")
    d.mocap_quat[0] = quaternion([0, 1, 0], np.pi / 4)  # the object's top: an edge along y
    d.qpos[3:7] = quaternion([1, 0, 0], np.pi / 4)  # the arm geom's bottom: an edge along x, above it
    for gap, apart in ((0.008, True), (0.002, False)):
        d.qpos[:3] = [0.0, 0.0, 2 * half * np.sqrt(2) + gap]  # no face normal separates them by the margin
        assert clear_at(m, d, bounds) == (apart, not apart), gap


def test_the_sweep_makes_the_passes_the_bound_test_leaves_at_each_posture() -> None:
    world = World("hoap3", "right", default_scene("hoap3", "right"))
    collision = ArmCollision(world)
    rng = np.random.default_rng(8)
    a, b = rng.uniform(world.arm.lower, world.arm.upper, (2, 16, world.arm.n))
    rows = np.ascontiguousarray(a + np.linspace(0.0, 1.0, 90)[:, None, None] * (b - a))  # (90, 16, n)
    test = rng.random(90) < 0.9
    _, first, _ = collision.sweep_batch(rows, test)
    m, d = collision.model, collision.data
    clear, bounds = kernels()["clear"], Bounds.of(m, collision._arm, collision._touchable).arrays()
    expected = []
    for i, j in enumerate(first):
        postures = np.flatnonzero(test[: len(rows) if j is None else j + 1])
        passes = 0
        for q in rows[postures, i]:
            collision.place(q)
            passes += not clear(d.geom_xpos, d.geom_xmat, d.geom_xpos, d.geom_xmat, *bounds)
        expected.append(passes)
    assert collision._compiled.passes.tolist() == expected
    assert 0 < sum(expected) < test.sum() * len(first) / 2  # some passes, most postures skipped


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_sweep_on_the_arms_chain_equals_the_python_sweep_for_every_robot(robot: str) -> None:
    world = World(robot, "right", default_scene(robot, "right"))
    collision = ArmCollision(world)
    assert collision._chain is not None and collision._chain.nbody < collision.model.nbody
    rng = np.random.default_rng(3)
    a, b = rng.uniform(world.arm.lower, world.arm.upper, (2, 6, world.arm.n))
    rows = np.ascontiguousarray(a + np.linspace(0.0, 1.0, 50)[:, None, None] * (b - a))
    test = np.ones(50, dtype=bool)
    hands, first, contact = collision.sweep_batch(rows, test)
    for i in range(rows.shape[1]):
        python = collision._sweep_rows(list(rows[:, i]), test.tolist())
        assert (first[i], contact[i]) == python[1:]
        end = len(rows) if first[i] is None else first[i]
        np.testing.assert_array_equal(hands[:end, i], python[0][:end])


def test_a_chain_that_does_not_lead_the_model_is_refused() -> None:
    collision = ArmCollision(World("hoap3", "right", default_scene("hoap3", "right")))
    moved = copy.copy(collision._chain)
    moved.body_pos[-1, 0] += 1e-12
    assert leads(collision._chain, collision.model) and not leads(moved, collision.model)
    bounds = Bounds.of(collision.model, collision._arm, collision._touchable)
    with pytest.raises(ValueError, match="chain"):
        CompiledSweep(collision.model, collision.data, collision._qslice.start, collision._site, bounds,
                      chain=moved)  # fmt: skip
