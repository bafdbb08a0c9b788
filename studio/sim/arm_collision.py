"""MuJoCo's own collision test of the arm along a rollout (thesis 4.6, 5.3).

The joint angles go into a private ``MjData`` of a copy of the :class:`studio.sim.world.World`'s model,
``mj_kinematics`` + ``mj_collision`` run, and a contact of an arm geom with an object or the table counts, as
:meth:`World.playback` counts it on the physics. The copy's collision masks are narrowed to the (arm geom,
object or table geom) pairs, so ``mj_collision`` skips every other pair.

:func:`borrowed_world` lends a World and its collision test compiled once per robot, arm and object
geometry (names, kinds, sizes), with the objects moved to the scene's positions as mocap bodies, so that a
re-plan after an object moved skips the compile; a lent pair is used by one thread at a time.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager

import mujoco
import numpy as np

from studio.exceptions import InvalidInput, RobotError
from studio.sim.compiled_sweep import Bounds, CompiledSweep, leads
from studio.sim.scene import Scene, arm_bodies, body_name, robot_collision_geoms
from studio.sim.world import World

CONTACT_MARGIN = 0.003
"""The kinematic test counts arm geoms closer than this to an object or the table as a contact [m]: the
played arm sags and lags by about this much under gravity (measured 2 mm at the hand), so a kinematic
pass closer than that would touch on the simulated arm."""
POOL_GEOMETRIES = 8
"""Object geometries (robot, arm, names, kinds, sizes) whose compiled worlds :func:`borrowed_world` keeps."""
POOL_IDLE = 4
"""Idle World/ArmCollision pairs kept per geometry (one per thread that re-plans at once)."""


class ArmCollision:
    """The MuJoCo collision test of one arm against the scene's objects and the table, on a private MjData.

    Parameters
    ----------
    world : World
        Its model (robot, table, scene objects) is cut to the arm and what it may touch
        (:func:`_arm_and_touchables`), with ``margin`` on the arm's geoms; its ``MjData`` is not touched.
    margin : float
        Distance [m] under which a geom pair counts as a contact (:data:`CONTACT_MARGIN`).
    """

    def __init__(self, world: World, margin: float = CONTACT_MARGIN) -> None:
        m = _arm_and_touchables(world)
        self.model = m
        self.data = mujoco.MjData(m)
        home = world.model.jnt_qposadr[
            [
                mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_JOINT, m.joint(j).name)
                for j in range(m.njnt)
            ]
        ]
        self._home = (m.jnt_qposadr.copy(), world.robot.home[home])
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in world.arm.joint_names]
        self._qpos = m.jnt_qposadr[joints]
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, world.arm.hand_site)
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        self._arm = collides & np.isin(m.geom_bodyid, arm_bodies(m, world.arm.joint_names[0]))
        robot_roots = m.body_rootid[m.geom_bodyid[robot_collision_geoms(m)]]
        self._touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], robot_roots)
        m.geom_margin[self._arm] = margin
        _only_arm_against_touchable(m, self._arm, self._touchable)
        first = int(self._qpos[0])
        contiguous = np.array_equal(self._qpos, np.arange(first, first + len(self._qpos)))
        self._qslice = slice(first, first + len(self._qpos)) if contiguous else self._qpos
        self._mocap = {
            o.name: int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body_name(o.name))])
            for o in world.scene
        }
        self._names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "?" for g in range(m.ngeom)]
        chain = _arm_and_touchables(world, touchables=False)
        self._chain = chain if leads(chain, m) else None  # else the sweep runs the kinematics of m
        self._compiled: CompiledSweep | None = None
        self.reset(world.scene)

    def __getstate__(self) -> dict:
        """Pickled without the compiled sweep, which points into this MjData's memory (rebuilt on use)."""
        return {**self.__dict__, "_compiled": None}

    def reset(self, scene: Scene) -> None:
        """The robot at home and the objects at their positions in ``scene`` (those it was built with)."""
        index, home = self._home
        self.data.qpos[index] = home
        for o in scene:
            self.data.mocap_pos[self._mocap[o.name]] = o.position

    def move(self, name: str, position: np.ndarray) -> None:
        """Move object ``name`` (its centre, [m]) in the collision world."""
        if name not in self._mocap:
            raise InvalidInput(f"name: object {name!r} not in {sorted(self._mocap)}", field="name")
        self.data.mocap_pos[self._mocap[name]] = position

    def place(self, q: np.ndarray) -> np.ndarray:
        """Put the arm at joint angles ``q`` (n,) (``mj_kinematics``); return the hand position (3,) [m]."""
        self.data.qpos[self._qpos] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self._site].copy()

    def contact(self) -> str | None:
        """``"arm geom/other geom"`` of the first contact of the arm where :meth:`place` put it, else None."""
        mujoco.mj_collision(self.model, self.data)
        return self._found() if self.data.ncon else None

    def _found(self) -> str | None:
        """The first arm contact among those ``mj_collision`` found (:meth:`contact`)."""
        arm, touchable = self._arm, self._touchable
        for g1, g2 in self.data.contact.geom[: self.data.ncon].tolist():
            for mine, other in ((g1, g2), (g2, g1)):
                if arm[mine] and touchable[other]:
                    return f"{self._names[mine]}/{self._names[other]}"
        return None

    def contact_at(self, q: np.ndarray) -> str | None:
        """:meth:`contact` with the arm at ``q`` (n,)."""
        self.place(q)
        return self.contact()

    def sweep(
        self, rows: Iterable[np.ndarray] | np.ndarray, test: Sequence[bool]
    ) -> tuple[np.ndarray, int | None, str | None]:
        """Put the arm at each of the S joint vectors ``rows`` (n,) in turn (an iterable is read one by one,
        so its rows may be made on the way), testing for contact where ``test`` (S,) holds.

        Returns the hand positions (S, 3) [m] (rows from the first contact on are not set), the index of
        the first row in contact (None if none) and that contact (:meth:`contact`). Equal to
        :meth:`place` then :meth:`contact` row by row; an array of rows (S, n) runs in the compiled loop
        (:meth:`sweep_batch`).
        """
        if not isinstance(rows, np.ndarray) or not isinstance(self._qslice, slice):
            return self._sweep_rows(rows, test)
        hands, first, contact = self.sweep_batch(np.asarray(rows, dtype=float)[:, None, :], test)
        return hands[:, 0], first[0], contact[0]

    def sweep_batch(
        self, rows: np.ndarray, test: Sequence[bool]
    ) -> tuple[np.ndarray, list[int | None], list[str | None]]:
        """:meth:`sweep` of N systems' rows (S, N, n) in one compiled loop
        (:class:`~studio.sim.compiled_sweep.CompiledSweep`): hands (S, N, 3), and each system's first row
        in contact and that contact (N,). Equal to N calls of :meth:`sweep`."""
        tested = np.asarray(test, dtype=bool)
        if rows.ndim != 3 or rows.shape[0] != len(tested) or rows.shape[2] != len(self._qpos):
            raise ValueError(f"rows: shape {rows.shape}, expected ({len(tested)}, N, {len(self._qpos)})")
        if not isinstance(self._qslice, slice):
            swept = [self._sweep_rows(list(rows[:, i]), tested.tolist()) for i in range(rows.shape[1])]
            return np.stack([h for h, _, _ in swept], axis=1), [s[1] for s in swept], [s[2] for s in swept]
        if self._compiled is None:
            bounds = Bounds.of(self.model, self._arm, self._touchable)
            self._compiled = CompiledSweep(
                self.model, self.data, self._qslice.start, self._site, bounds, chain=self._chain
            )
        rows = np.ascontiguousarray(rows, dtype=float)
        n_rows, n_systems = rows.shape[:2]
        hands = np.empty((n_rows, n_systems, 3))
        first: list[int | None] = [None] * n_systems
        contact: list[str | None] = [None] * n_systems
        start = np.zeros(n_systems, dtype=np.int64)
        while np.any(start < n_rows):
            found = self._compiled.run(rows, tested, hands, start)
            start[:] = n_rows
            for i in np.flatnonzero(found >= 0).tolist():
                j = int(found[i])
                hand = self.place(rows[j, i])  # The data hold the last system's posture: test row j again.
                if (found_contact := self.contact()) is not None:
                    first[i], contact[i] = j, found_contact
                else:
                    hands[j, i], start[i] = hand, j + 1  # A contact the test does not count.
        return hands, first, contact

    def _sweep_rows(
        self, rows: Iterable[np.ndarray], test: Sequence[bool]
    ) -> tuple[np.ndarray, int | None, str | None]:
        """:meth:`sweep` of rows read one by one, in Python."""
        m, d = self.model, self.data
        qpos, index, site = d.qpos, self._qslice, d.site_xpos[self._site]
        kinematics, collision = mujoco.mj_kinematics, mujoco.mj_collision
        hands = np.empty((len(test), 3))
        for j, (tested, q) in enumerate(zip(test, rows, strict=True)):
            qpos[index] = q
            kinematics(m, d)
            if tested:
                collision(m, d)
                if d.ncon and (found := self._found()) is not None:
                    return hands, j, found
            hands[j] = site
        return hands, None, None


class _Pool:
    """Idle (World, ArmCollision) pairs per object geometry, least recently used geometry dropped first."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._idle: OrderedDict[tuple, list[tuple[World, ArmCollision]]] = OrderedDict()

    def take(self, key: tuple) -> tuple[World, ArmCollision] | None:
        with self._lock:
            idle = self._idle.get(key)
            return idle.pop() if idle else None

    def give(self, key: tuple, pair: tuple[World, ArmCollision]) -> None:
        with self._lock:
            idle = self._idle.setdefault(key, [])
            self._idle.move_to_end(key)
            if len(idle) < POOL_IDLE:
                idle.append(pair)
            while len(self._idle) > POOL_GEOMETRIES:
                self._idle.popitem(last=False)


_POOL = _Pool()


@contextmanager
def borrowed_world(robot: str, arm: str, scene: Scene) -> Iterator[tuple[World, ArmCollision]]:
    """A ``World(robot, arm, scene)`` and its :class:`ArmCollision`, lent for the ``with`` block.

    Equal to building both afresh (same errors, same results) but compiled once per robot, arm and object
    geometry: a pair lent before is reset (:meth:`World.reset`, :meth:`ArmCollision.reset`) with the objects
    at ``scene``'s positions, placed (:func:`studio.sim.scene.place`) and checked clear of the robot as
    ``World`` checks them. The block has the pair to itself (no other thread gets it until it ends).
    """
    key = (robot, arm, scene.geometry)
    pair = _POOL.take(key)
    if pair is None:
        world = World(robot, arm, scene)
        pair = (world, ArmCollision(world))
    else:
        world, collision = pair
        try:
            world.rearrange(scene)
        except Exception:
            _POOL.give(key, pair)
            raise
        collision.reset(world.scene)
    try:
        yield pair
    finally:
        _POOL.give(key, pair)


def _arm_and_touchables(world: World, touchables: bool = True) -> mujoco.MjModel:
    """The world's model cut to what the arm's collision test reads, compiled: the arm (the subtree of its
    first joint's body) with its colliding geoms, the bodies that carry it (without their geoms), and
    every colliding geom outside the robot (objects, table, floor). The other limbs, visual geoms,
    actuators, sensors, exclusions and keyframes go: MuJoCo then has far less to do per posture, and the
    kept geoms sit where the world puts them (to rounding), the other joints at the robot's home pose.
    Without ``touchables``, the kinematic chain alone: the other bodies of the world, lights and cameras go
    too (its bodies, joints, geoms and sites are the first of the cut model's)."""
    spec = world.spec.copy()
    first = spec.joint(world.arm.joint_names[0]).parent
    carriers, body = [], first.parent
    while body.name != spec.worldbody.name:
        carriers.append(body)
        body = body.parent
    kept = {first.name, *(b.name for b in carriers)}
    for body in carriers:
        for child in list(body.bodies):
            if child.name not in kept:
                spec.delete(child)
        for geom in list(body.geoms):
            spec.delete(geom)
    for geom in list(spec.geoms):
        if geom.contype == 0 and geom.conaffinity == 0:
            spec.delete(geom)
    for element in (*spec.actuators, *spec.sensors, *spec.excludes, *spec.keys):
        spec.delete(element)
    if not touchables:
        others = [b for b in spec.worldbody.bodies if b.name not in kept]
        for element in (*others, *spec.lights, *spec.cameras):
            spec.delete(element)
    try:
        return spec.compile()
    except ValueError as error:
        raise RobotError(f"robot {world.robot.name}: collision model: {error}", field="robot") from None


def _only_arm_against_touchable(model: mujoco.MjModel, arm: np.ndarray, touchable: np.ndarray) -> None:
    """Restrict ``model``'s collision masks to the pairs (arm geom, touchable geom), the only contacts that
    :meth:`ArmCollision.contact` counts, so that ``mj_collision`` skips every other pair. Left as it is when
    some such pair does not collide under the model's own masks (the restriction would then add it)."""
    contype, conaffinity = model.geom_contype, model.geom_conaffinity
    a, o = np.flatnonzero(arm), np.flatnonzero(touchable)
    allowed = contype[a][:, None] & conaffinity[o][None, :] | contype[o][None, :] & conaffinity[a][:, None]
    if model.npair or not np.all(allowed):
        return
    contype[:], conaffinity[:] = 0, 0
    contype[a], conaffinity[a] = 1, 2
    contype[o], conaffinity[o] = 2, 1
