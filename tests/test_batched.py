"""The batched rollout against plain reference loops: the DS loop (:meth:`ModulatedDS.run`, N systems as
arrays) against each system stepped alone on Python floats (4.1-4.11), equal to 1e-12; the compiled
collision sweep against the same MuJoCo calls made row by row from Python (4.6)."""

import math
import pickle

import mujoco
import numpy as np
import pytest

from studio.learn.dynamics import ModulatedDS
from studio.learn.modulation import GAMMA_TIME_SCALE, gamma_v2_step
from studio.sim.arm_collision import CONTACT_MARGIN, ArmCollision
from studio.sim.compiled_sweep import Bounds, kernels, ncon_view
from studio.sim.world import World
from studio.tasks.box import default_scene

LOWER, UPPER = np.array([-1.5, -1.6, -1.0, -2.0]), np.array([1.5, 0.2, 1.0, 0.0])


def reference(ds: ModulatedDS, p0: np.ndarray, goal: np.ndarray, n_steps: int) -> tuple[list, list]:
    """One system (d,) stepped by (4.1-4.11) written out, coordinate by coordinate."""
    n = len(ds.modulation)
    p, v = [float(x) for x in p0], [0.0] * len(p0)
    g, g_velocity = 1.0, 0.0
    positions, velocities = [list(p)], [list(v)]
    for k in range(n_steps):
        gamma = g if k < n else 0.0
        factors = []
        for c in range(len(p)):
            lo, hi = float(ds.lower[c]), float(ds.upper[c])
            z = min(max(1.52 * (p[c] - 0.5 * (lo + hi)) / (hi - lo), -0.999), 0.999)
            inside = lo <= p[c] <= hi
            factors.append(min(max(1.0 - abs(math.atanh(z)) ** 10, 0.0), 1.0) if inside else 0.0)
        for c in range(len(p)):
            a = ds.alpha * (-v[c] + ds.beta * (goal[c] - p[c]))  # (4.1)
            speed = v[c] + ds.dt * a  # (4.2)
            if k < n:
                speed = (1.0 - gamma) * speed + gamma * float(ds.modulation[k][c])  # (4.3)
            v[c] = factors[c] * speed  # (4.10)
            p[c] = min(max(p[c] + ds.dt * v[c], float(ds.lower[c])), float(ds.upper[c]))  # (4.9)
        if k < n:
            g, g_velocity = gamma_v2_step(g, g_velocity, ds.tau, GAMMA_TIME_SCALE / n)  # (4.5-4.8)
        positions.append(list(p))
        velocities.append(list(v))
    return positions, velocities


@pytest.mark.parametrize("n_systems", [1, 55])
def test_the_batched_loop_equals_a_reference_step_loop_to_1e_12(n_systems: int) -> None:
    rng = np.random.default_rng(11)
    modulation = rng.normal(0.0, 0.8, (150, n_systems, 4))
    ds = ModulatedDS(modulation, 0.01, tau=70.0, lower=LOWER, upper=UPPER)
    starts = rng.uniform(LOWER, UPPER, (n_systems, 4))
    starts[0] = LOWER + 0.001 * (UPPER - LOWER)  # L near 0 at the start
    goal = rng.uniform(LOWER, UPPER)
    run = ds.run(ds.initial_state(starts), goal, 220)  # the profile ends at step 150, the DS runs on
    for i in range(n_systems):
        single = ModulatedDS(modulation[:, i], 0.01, tau=70.0, lower=LOWER, upper=UPPER)
        positions, velocities = reference(single, starts[i], goal, 220)
        np.testing.assert_allclose(run.position[:, i], positions, rtol=0, atol=1e-12)
        np.testing.assert_allclose(run.velocity[:, i], velocities, rtol=0, atol=1e-12)
    assert np.all(run.position[-1] >= LOWER) and np.all(run.position[-1] <= UPPER)
    assert np.any(np.abs(run.velocity[1:, 0]) < 1e-3)  # the system that starts near a limit is slowed


def test_the_compiled_sweep_equals_the_python_sweep() -> None:
    world = World("hoap3", "right", default_scene("hoap3", "right"))
    collision = ArmCollision(world)
    rng = np.random.default_rng(2)
    outcomes = []
    for _ in range(12):
        a, b = rng.uniform(world.arm.lower, world.arm.upper, (2, world.arm.n))
        rows = a + np.linspace(0.0, 1.0, 60)[:, None] * (b - a)  # a straight sweep in joint space
        test = rng.random(60) < 0.7
        compiled = collision.sweep(rows, test)
        python = collision._sweep_rows(list(rows), test.tolist())
        assert compiled[1:] == python[1:]
        end = len(rows) if compiled[1] is None else compiled[1]
        np.testing.assert_array_equal(compiled[0][:end], python[0][:end])
        outcomes.append(compiled[1] is None)
    assert 0 < sum(outcomes) < len(outcomes)  # sweeps with and without a contact are compared
    ncon = ncon_view(collision.data)
    mujoco.mj_collision(collision.model, collision.data)
    assert ncon[0] == collision.data.ncon


def test_a_collision_test_that_has_swept_can_be_pickled() -> None:
    world = World("hoap3", "right", default_scene("hoap3", "right"))
    collision = ArmCollision(world)
    rows = np.linspace(world.arm.lower, world.arm.upper, 40)
    test = np.ones(40, dtype=bool)
    swept = collision.sweep(rows, test)
    copy = pickle.loads(pickle.dumps(collision))
    again = copy.sweep(rows, test)
    assert again[1:] == swept[1:]
    np.testing.assert_array_equal(again[0][: swept[1]], swept[0][: swept[1]])


def test_the_bound_test_skips_only_postures_without_a_contact() -> None:
    world = World("hoap3", "right", default_scene("hoap3", "right"))
    collision = ArmCollision(world)
    m, d = collision.model, collision.data
    clear, bounds = kernels()["clear"], Bounds.of(m, collision._arm, collision._touchable).arrays()
    rng = np.random.default_rng(4)
    a, b = rng.uniform(world.arm.lower, world.arm.upper, (2, 300, world.arm.n))
    postures = a + rng.random((300, 1)) * (b - a)  # points between random pairs: many graze an object
    skipped = touching = 0
    for q in postures:
        collision.place(q)
        skip = clear(d.geom_xpos, d.geom_xmat, d.geom_xpos, d.geom_xmat, *bounds)
        mujoco.mj_collision(m, d)
        contact = d.ncon > 0 and collision._found() is not None
        assert not (skip and contact), q
        skipped += skip
        touching += contact
    assert touching >= 20 and skipped >= 50  # both kinds of posture are met
    assert Bounds.of(m, collision._arm, collision._touchable).margin[0] >= CONTACT_MARGIN


def test_the_threaded_sweep_equals_the_one_thread_sweep_exactly() -> None:
    from studio.sim.compiled_sweep import CompiledSweep

    world = World("hoap3", "right", default_scene("hoap3", "right"))
    collision = ArmCollision(world)
    for o in world.scene:  # objects away from the model's own positions: each MjData must hold them
        collision.move(o.name, np.asarray(o.position) + [0.0, 0.04, 0.03])
    rng = np.random.default_rng(7)
    a, b = rng.uniform(world.arm.lower, world.arm.upper, (2, 9, world.arm.n))
    rows = np.ascontiguousarray(a + np.linspace(0.0, 1.0, 80)[:, None, None] * (b - a))  # (80, 9, n)
    test = rng.random(80) < 0.8
    start = rng.integers(0, 20, 9)
    bounds = Bounds.of(collision.model, collision._arm, collision._touchable)
    where = (collision.model, collision.data, collision._qslice.start, collision._site, bounds)
    swept = []
    for threads, chain in ((1, None), (2, None), (3, None), (1, collision._chain), (2, collision._chain)):
        sweep = CompiledSweep(*where, threads, chain=chain)  # kinematics of the model or of the arm chain
        hands = np.full((80, 9, 3), np.nan)
        swept.append((sweep.run(rows, test, hands, start), hands))
    found = swept[0][0]
    assert 0 < np.count_nonzero(found >= 0) < 9  # systems with and without a contact
    for other, hands in swept[1:]:
        np.testing.assert_array_equal(other, found)
        np.testing.assert_array_equal(hands, swept[0][1])  # NaN where unwritten, in the same places
    with pytest.raises(ValueError, match="threads"):
        CompiledSweep(*where, 0)


def _sweep_in_a_child(queue) -> None:
    from studio.sim import compiled_sweep

    compiled_sweep.THREADS = 2
    world = World("hoap3", "right", default_scene("hoap3", "right"))
    rows = np.linspace(world.arm.lower, world.arm.upper, 40)[:, None, :].repeat(4, axis=1)
    queue.put(ArmCollision(world).sweep_batch(rows, np.ones(40, dtype=bool))[1])


def test_a_forked_child_sweeps_in_threads_after_its_parent_did() -> None:
    import multiprocessing

    from studio.sim import compiled_sweep

    world = World("hoap3", "right", default_scene("hoap3", "right"))
    rows = np.linspace(world.arm.lower, world.arm.upper, 40)[:, None, :].repeat(4, axis=1)
    sweep = compiled_sweep.CompiledSweep
    collision = ArmCollision(world)
    bounds = Bounds.of(collision.model, collision._arm, collision._touchable)
    collision._compiled = sweep(collision.model, collision.data, collision._qslice.start, collision._site,
                                bounds, 2)  # fmt: skip
    expected = collision.sweep_batch(rows, np.ones(40, dtype=bool))[1]  # the parent's sweep threads start
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_sweep_in_a_child, args=(queue,))
    child.start()
    child.join(60)
    if child.is_alive():
        child.kill()
    assert child.exitcode == 0  # not stuck waiting on the parent's threads, absent in the child
    assert queue.get(timeout=5) == expected
