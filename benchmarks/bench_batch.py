"""One Taguchi iteration's batch on the box task with the obstacle, each part beside its floor (4.6, 4.7).

The batch is 55 kinematic rollouts of 400 steps (L54's rows and the confirmation run), 4-DOF HOAP-3 arm,
MuJoCo collision test every step. Printed in CPU time (median of the repeats, ms):

- the DS integration (``ModulatedDS.run`` of the 55 systems) beside the compiled step loop alone on
  prepared arrays;
- the collision sweep (``ArmCollision.sweep_batch`` of the 55 systems) beside the MuJoCo calls it makes in
  a bare compiled loop: ``mj_kinematics`` of the arm's chain at every posture it visits (up to each
  system's first contact) and, where the bound test leaves a collision pass, the chain's frames copied to
  the collision model and ``mj_collision``; beside the calls main's sweep made (``mj_kinematics`` of the
  collision model, a pass where its face-axes-only bound test left one), and the calls made without the
  bound test (a pass at every tested posture), compiled and from a plain Python loop;
- the whole batch (``rollout_batch``: profiles, DS, sweep, scoring) beside its floor, the DS step loop and
  the MuJoCo calls it makes (and with main's calls), with the targets (<= 25 ms, within 1.5x of the
  floor);
- the same batch played on the physics (``physics=True``: the arm's physics model, :data:`THREADS` threads)
  beside its ``mj_step`` calls in one ``mujoco.rollout`` call, on the whole robot (one thread) and on the
  arm's physics model.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--repeats 15]``. Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import replace

import mujoco
import mujoco.rollout
import numba
import numpy as np

from studio.arm.ds_model import fit_ds_model
from studio.arm.rollout import ArmReachingProblem, relearning_problem
from studio.learn.ds_loop import _columns, _loop, _schedule
from studio.learn.dynamics import ModulatedDS
from studio.sim.arm_physics import THREADS
from studio.sim.compiled_sweep import FRAMES, Bounds, _library, kernels
from studio.sim.playback import CONTROL
from studio.sim.tracking import control_schedule
from studio.tasks.box import default_scene, demonstrate

ROBOT, ARM = "hoap3", "right"
ROWS = 55


def cpu_ms(function: Callable[[], object], repeats: int) -> float:
    """Median CPU time of ``function`` over ``repeats`` calls [ms]."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        function()
        times.append(time.process_time() - start)
    return 1e3 * float(np.median(times))


def batch(seed: int = 0) -> tuple[ArmReachingProblem, np.ndarray]:
    """The box problem with the obstacle and 55 parameter rows: the initial means and 54 uniform draws."""
    problem = relearning_problem(
        ROBOT, ARM, default_scene(ROBOT, ARM), model=fit_ds_model(demonstrate(ROBOT, ARM, 6, 1))
    )
    low, high = problem.bounds()
    rows = np.random.default_rng(seed).uniform(low, high, (ROWS, len(low)))
    rows[0] = problem.initial_parameters()
    return problem, rows


def the_ds(problem: ArmReachingProblem, rows: np.ndarray) -> ModulatedDS:
    """The DS of the batch, as :meth:`ArmReachingProblem.simulate` builds it."""
    s = problem.setup
    return ModulatedDS(problem.policy.profile(rows), s.model.dt, tau=problem.tau, lower=s.arm.lower,
                       upper=s.arm.upper)  # fmt: skip


def ds_floor(ds: ModulatedDS, state, goal: np.ndarray, n_steps: int) -> Callable[[], None]:
    """The compiled step loop alone, on arrays prepared once as
    :func:`~studio.learn.ds_loop.run_steps` prepares them."""
    n = len(ds.modulation)
    _, steps, used, _ = _schedule(ds.gamma, ds.tau, ds.dt, n, 0.0, 1.0, 0.0, n_steps)
    _, p0, v0, g, modulation, (lower, upper, mean, gain) = _columns(ds, state, goal, steps)
    gamma = np.array(used)
    a, b = (1 - gamma) * (1 - ds.dt * ds.alpha), (1 - gamma) * ds.dt * ds.alpha * ds.beta
    modulation *= gamma[:, None]
    position, velocity = np.empty((n_steps + 1, p0.size)), np.empty((n_steps + 1, p0.size))
    position[0], velocity[0] = p0, v0
    loop = _loop()
    return lambda: loop(a, b, modulation, g, lower, upper, mean, gain, np.ones(p0.size), True, ds.dt,
                        position, velocity)  # fmt: skip


def visited(problem: ArmReachingProblem, rows: np.ndarray) -> tuple[np.ndarray, ...]:
    """The postures (K, n) the sweep of the batch puts the arm in (each system's start, then its steps up to
    its first contact, inclusive), whether each is tested (K,), whether the bound test leaves it a
    collision pass (K,) (:class:`~studio.sim.compiled_sweep.Bounds`), and whether main's bound test (face
    axes only, :func:`faces_clear`) left it one (K,)."""
    ds = the_ds(problem, rows)
    free = ds.run(ds.initial_state(np.tile(problem.start, (ROWS, 1))), problem.goal, problem.n_steps)
    c = problem.setup.collision
    test = np.arange(problem.n_steps + 1) > 0
    _, firsts, _ = c.sweep_batch(free.position, test)
    postures, tested = [], []
    for i, first in enumerate(firsts):
        end = problem.n_steps + 1 if first is None else first + 1
        postures.append(free.position[:end, i])
        tested.append(test[:end])
    stacked, tested = np.concatenate(postures), np.concatenate(tested)
    clear, bounds = kernels()["clear"], Bounds.of(c.model, c._arm, c._touchable).arrays()
    passes, faces = np.zeros(len(stacked), bool), np.zeros(len(stacked), bool)
    xpos, xmat = c.data.geom_xpos, c.data.geom_xmat
    for j in np.flatnonzero(tested):
        c.place(stacked[j])
        passes[j] = not clear(xpos, xmat, xpos, xmat, *bounds)
        faces[j] = not faces_clear(xpos, xmat, *bounds)
    return stacked, tested, passes, faces


@numba.njit
def _faces_apart(xpos, xmat, a, abox, o, obox, m):
    """Whether a separating axis (a face normal of either) holds geoms a and o's boxes (their
    ``geom_aabb``) farther apart than m."""
    d = (0.0, 0.0, 0.0)  # from o's box centre to a's, in the world
    for r in range(3):
        shift = xpos[a, r] - xpos[o, r]
        for k in range(3):
            shift += xmat[a, 3 * r + k] * abox[k] - xmat[o, 3 * r + k] * obox[k]
        d = (d[1], d[2], shift)
    for first, second, fbox, sbox in ((o, a, obox, abox), (a, o, abox, obox)):
        for j in range(3):
            gap = 0.0
            for r in range(3):
                gap += d[r] * xmat[first, 3 * r + j]
            gap = abs(gap) - fbox[3 + j]
            for k in range(3):
                cosine = 0.0
                for r in range(3):
                    cosine += xmat[first, 3 * r + j] * xmat[second, 3 * r + k]
                gap -= sbox[3 + k] * abs(cosine)
            if gap > m:
                return True
    return False


@numba.njit
def faces_clear(xpos, xmat, arm, arm_box, arm_radius, touchable, kind, box, radius, margin):
    """Main's bound test before this branch's (a copy): spheres, boxes, the face normals of each box pair."""
    m = margin[0]
    for i in range(len(arm)):
        a = arm[i]
        r = arm_radius[i] + m
        for p in range(len(touchable)):
            o = touchable[p]
            if kind[p] == 2:
                return False
            s0, s1, s2 = xpos[a, 0] - xpos[o, 0], xpos[a, 1] - xpos[o, 1], xpos[a, 2] - xpos[o, 2]
            if kind[p] == 0:  # the half-space under the plane (its normal: the frame's z)
                if s0 * xmat[o, 2] + s1 * xmat[o, 5] + s2 * xmat[o, 8] <= r:
                    return False
                continue
            if s0 * s0 + s1 * s1 + s2 * s2 > (r + radius[p]) ** 2:
                continue  # the bounding spheres are apart
            outside = 0.0  # the bounding sphere against o's box, in o's frame
            for k in range(3):
                local = s0 * xmat[o, k] + s1 * xmat[o, 3 + k] + s2 * xmat[o, 6 + k] - box[p, k]
                excess = abs(local) - box[p, 3 + k]
                if excess > 0.0:
                    outside += excess * excess
            if outside > r * r:
                continue
            if not _faces_apart(xpos, xmat, a, arm_box[i], o, box[p], m):
                return False
    return True


@numba.njit
def _bare_calls(kinematics, collision, model, data, qpos, first, postures, test):
    for j in range(postures.shape[0]):
        for k in range(postures.shape[1]):
            qpos[first + k] = postures[j, k]
        kinematics(model, data)
        if test[j]:
            collision(model, data)


@numba.njit
def _chain_calls(kinematics, collision, model, data, chain, chain_data, qpos, model_qpos, first, postures,
                 test, sources, targets):  # fmt: skip
    for j in range(postures.shape[0]):
        for k in range(postures.shape[1]):
            qpos[first + k] = postures[j, k]
        kinematics(chain, chain_data)
        if test[j]:  # the collision pass's input: the arm where the chain's kinematics put it
            model_qpos[:] = qpos
            for f in range(len(sources)):
                targets[f][: sources[f].shape[0]] = sources[f]
            collision(model, data)


def collision_floors(problem: ArmReachingProblem, postures: np.ndarray, test: np.ndarray) -> tuple:
    """The mj_kinematics of the collision model at ``postures`` and the mj_collision where ``test`` holds:
    (compiled loop, Python loop); and the calls the sweep makes (a compiled loop): the kinematics of the
    arm's chain at ``postures`` and, where ``test`` holds, the chain's frames copied to the model
    (:data:`~studio.sim.compiled_sweep.FRAMES`, as the sweep does) and mj_collision."""
    c = problem.setup.collision
    m, d = c.model, c.data
    first = int(c._qslice.start)
    library = _library()
    kinematics, collision = library.mj_kinematics, library.mj_collision
    chain = c._chain
    chain_data = mujoco.MjData(chain)
    chain_data.qpos[:] = d.qpos
    mujoco.mj_kinematics(m, d)
    frames = [tuple(getattr(x, f) for f in FRAMES) for x in (chain_data, d)]

    def compiled() -> None:
        _bare_calls(kinematics, collision, m._address, d._address, d.qpos, first, postures, test)

    def chained() -> None:
        _chain_calls(kinematics, collision, m._address, d._address, chain._address, chain_data._address,
                     chain_data.qpos, d.qpos, first, postures, test, *frames)  # fmt: skip

    def python() -> None:
        qpos, index = d.qpos, c._qslice
        for q, tested in zip(postures, test.tolist(), strict=True):
            qpos[index] = q
            mujoco.mj_kinematics(m, d)
            if tested:
                mujoco.mj_collision(m, d)

    return compiled, python, chained


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats
    problem, rows = batch()
    rng = np.random.default_rng(0)
    ds = the_ds(problem, rows)
    state = ds.initial_state(np.tile(problem.start, (ROWS, 1)))
    postures, test, passes, faces = visited(problem, rows)
    _, _, made = collision_floors(problem, postures, passes)
    before, _, _ = collision_floors(problem, postures, faces)
    every, python, _ = collision_floors(problem, postures, test)
    floor_ds = ds_floor(ds, state, problem.goal, problem.n_steps)
    free = ds.run(state, problem.goal, problem.n_steps)
    flags = np.arange(problem.n_steps + 1) > 0

    def sweep() -> None:
        problem.setup.collision.sweep_batch(free.position, flags)

    for warm in (floor_ds, made, before, every, sweep, lambda: problem.rollout_batch(rows, rng)):
        warm()  # compile and cache
    ds_ms, ds_floor_ms = (cpu_ms(lambda: ds.run(state, problem.goal, problem.n_steps), repeats),
                          cpu_ms(floor_ds, repeats))  # fmt: skip
    sweep_ms, made_ms, before_ms = cpu_ms(sweep, repeats), cpu_ms(made, repeats), cpu_ms(before, repeats)
    every_ms, python_ms = cpu_ms(every, repeats), cpu_ms(python, repeats)
    batch_ms = cpu_ms(lambda: problem.rollout_batch(rows, rng), repeats)
    floor_ms, floor_before_ms = ds_floor_ms + made_ms, ds_floor_ms + before_ms
    print(f"{ROWS} rollouts of {problem.n_steps} steps; {len(postures)} postures swept (to each first "
          f"contact), {int(test.sum())} tested, {int(passes.sum())} left a collision pass by the bound "
          f"test ({int(faces.sum())} by main's, face axes only)")  # fmt: skip
    print(f"DS integration:     {ds_ms:6.1f} ms | floor, the compiled step loop alone: {ds_floor_ms:6.1f} ms")
    print(f"collision sweep:    {sweep_ms:6.1f} ms | floor, the MuJoCo calls it makes (mj_kinematics of the "
          f"arm's chain, mj_collision at {int(passes.sum())} passes): {made_ms:6.1f} ms compiled | main's "
          f"calls (mj_kinematics of the collision model, {int(faces.sum())} passes): {before_ms:6.1f} ms | "
          f"a pass at every tested posture: {every_ms:6.1f} ms compiled, {python_ms:6.1f} ms from a Python "
          f"loop")  # fmt: skip
    print(f"the whole batch:    {batch_ms:6.1f} ms | floor, DS loop + the MuJoCo calls it makes: "
          f"{floor_ms:6.1f} ms, {batch_ms / floor_ms:.2f}x | with main's calls: {floor_before_ms:6.1f} ms, "
          f"{batch_ms / floor_before_ms:.2f}x (targets <= 25 ms, <= 1.5x)")  # fmt: skip
    physics = replace(problem, physics=True)
    physics.rollout_batch(rows, rng)  # compiles the arm's physics model
    played, played_wall = cpu_and_wall(lambda: physics.rollout_batch(rows, rng), 3)
    whole, cut, steps = physics_floors(physics, free.position)
    cut_cpu, cut_wall = cpu_and_wall(cut, 3)
    whole_cpu = cpu_and_wall(whole, 1)[0]
    print(f"physics batch:      {played_wall:6.2f} s wall, {played:.2f} s CPU ({THREADS} threads) | floors, "
          f"the same {steps} mj_step in one mujoco.rollout call: the whole robot {whole_cpu:.2f} s CPU, the "
          f"arm's physics model {cut_cpu:.2f} s CPU, {cut_wall:.2f} s wall ({THREADS} threads) "
          f"(target < 0.6 s)")  # fmt: skip


def cpu_and_wall(function: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median CPU and wall time of ``function`` over ``repeats`` calls [s]."""
    times = []
    for _ in range(repeats):
        cpu, wall = time.process_time(), time.perf_counter()
        function()
        times.append((time.process_time() - cpu, time.perf_counter() - wall))
    return float(np.median([c for c, _ in times])), float(np.median([w for _, w in times]))


def physics_floors(problem: ArmReachingProblem, joints: np.ndarray) -> tuple[Callable, Callable, int]:
    """The physics steps of the played batch (the joint paths (S+1, N, n)) in one ``mujoco.rollout`` call
    without reading anything back: on the whole robot's model with the controls :meth:`World.playback`
    makes (one thread), and on the arm's physics model with those of :meth:`World.playback_batch`
    (:data:`THREADS`). Returns both calls and the number of steps."""
    world, dt = problem.setup.world, problem.setup.model.dt
    m, d = world.model, world.data
    paths = [joints[:, i] for i in range(joints.shape[1])]
    starts = np.empty((len(paths), mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    controls = []
    for i, q in enumerate(paths):
        world.set_joint_positions(q[0])
        mujoco.mj_getState(m, d, starts[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        controls.append(control_schedule(d.ctrl, world._actuator, q, dt))
    world.reset()
    controls, arm = np.stack(controls), world._physics
    cut_starts, cut_controls, warmstart = arm.inputs(d, paths, dt)
    warmstarts = np.tile(warmstart, (len(paths), 1))
    pool, datas = mujoco.rollout.Rollout(nthread=THREADS), [mujoco.MjData(arm.model) for _ in range(THREADS)]

    def whole() -> None:
        mujoco.rollout.rollout(m, d, starts, controls)

    def cut() -> None:
        pool.rollout(arm.model, datas, cut_starts, cut_controls, control_spec=CONTROL,
                     initial_warmstart=warmstarts)  # fmt: skip

    return whole, cut, controls.shape[0] * controls.shape[1]


if __name__ == "__main__":
    main()
