"""The inner loop of :meth:`studio.sim.arm_collision.ArmCollision.sweep`, compiled (thesis 4.6, 5.3).

A numba loop (numba: BSD-2-Clause) calls MuJoCo's own ``mj_kinematics`` and ``mj_collision`` from its C
library (the one the ``mujoco`` bindings load) on the ``MjData``'s memory: for each of N systems, per
posture it writes the joint angles, runs the kinematics, copies the hand site and, where asked, runs the
collision pass and reads the contact count, without going back to Python. The kinematics may run on the
arm's kinematic chain alone (a model whose bodies, joints, geoms and sites are the first of the collision
model's, :func:`leads`): their frames are then the same bit for bit, and are copied to the collision
model's ``MjData`` before a collision pass (:data:`FRAMES`), the objects' frames being set once a sweep.

Before a collision pass a bound test (:class:`Bounds`) asks whether any arm geom can be within the contact
margin of a touchable geom: the arm geom lies inside its bounding sphere (``geom_rbound`` about
``geom_xpos``, the sphere MuJoCo's own filter uses) and its box (``geom_aabb``), the touchable one inside its
box or below its plane; two boxes are apart when one of their 15 separating axes (face normals, edge
cross products) holds them apart, the axes MuJoCo's own box-box test rejects a pair on. When every such
distance exceeds the margin, ``mj_collision`` could find no contact of the arm and is skipped. The result
equals the same calls made one by one from Python. numba is imported, and the loop compiled (or read from
numba's cache), on first use.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np

_LOCK = threading.Lock()
_COMPILED: dict[str, object] = {}
_SENTINELS = (0x5A3C1E07, 0x1E075A3C)
"""Two contact counts no collision pass gives, written in turn to find ``ncon`` (:func:`ncon_offset`)."""
_WINDOW = 2048
"""Bytes searched for ``ncon`` after ``solver_fwdinv``, the last array the bindings show before it (in the
struct, the warning and timer statistics lie between them; many more fields follow, so the window stays inside
the struct)."""


def _library() -> ctypes.CDLL:
    """MuJoCo's C library as the bindings loaded it, with the two functions' C signatures."""
    found = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not found:
        raise ImportError(f"no libmujoco.so* beside {mujoco.__file__}")
    library = ctypes.CDLL(found[0])
    for name in ("mj_kinematics", "mj_collision"):
        function = getattr(library, name)
        function.argtypes, function.restype = [ctypes.c_void_p, ctypes.c_void_p], None
    return library


@functools.cache
def ncon_offset() -> int:
    """Where ``ncon`` lies in MuJoCo's ``mjData`` struct, in bytes from its start.

    The bindings give ``ncon`` as a Python int, not its address. It is found once per process on a private
    ``MjData`` of an empty model (no other thread can touch it), in a small window after ``solver_fwdinv``
    whose address the bindings do show: exactly one offset must hold both sentinel values written in turn.
    """
    data = mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>"))
    start = data.solver_fwdinv.ctypes.data + data.solver_fwdinv.nbytes
    window = np.ctypeslib.as_array((ctypes.c_int32 * (_WINDOW // 4)).from_address(start))
    offsets: set[int] | None = None
    for value in _SENTINELS:
        data.ncon = value
        hits = {start - data._address + 4 * int(i) for i in np.flatnonzero(window == value)}
        offsets = hits if offsets is None else offsets & hits
    if offsets is None or len(offsets) != 1:
        raise RuntimeError(f"the contact count of MuJoCo {mujoco.__version__}'s mjData was not found")
    return offsets.pop()


def ncon_view(data: mujoco.MjData) -> np.ndarray:
    """A (1,) int32 view of ``data``'s contact count ``ncon`` in the C struct (:func:`ncon_offset`)."""
    return np.ctypeslib.as_array((ctypes.c_int32 * 1).from_address(data._address + ncon_offset()))


SLACK = 1e-6
"""Added to the margin [m], so that rounding in MuJoCo's distance computations cannot beat the test."""
PLANE, BOX, ANY = 0, 1, 2
"""How a touchable geom is bounded: its plane (a half-space), its box (``geom_aabb``), or not at all (a
height field or SDF: the collision pass always runs)."""


@dataclass(frozen=True)
class Bounds:
    """What the bound test reads: arm geoms ``arm`` (A,) and touchable geoms ``touchable`` (O,), each with
    its box in its frame (``geom_aabb``: centre, half sizes) ``arm_box`` (A, 6), ``box`` (O, 6) and its
    bounding radius ``arm_radius`` (A,), ``radius`` (O,) [m]; ``kind`` (O,) (:data:`PLANE`, :data:`BOX`,
    :data:`ANY`); ``margin`` (1,): the largest contact margin + :data:`SLACK` [m]."""

    arm: np.ndarray
    arm_box: np.ndarray
    arm_radius: np.ndarray
    touchable: np.ndarray
    kind: np.ndarray
    box: np.ndarray
    radius: np.ndarray
    margin: np.ndarray

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the compiled functions take them (:func:`kernels`)."""
        return (self.arm, self.arm_box, self.arm_radius, self.touchable, self.kind, self.box, self.radius,
                self.margin)  # fmt: skip

    @classmethod
    def of(cls, model: mujoco.MjModel, arm: np.ndarray, touchable: np.ndarray) -> Bounds:
        """The bounds of the pairs (arm geom, touchable geom) of ``model`` (boolean masks (ngeom,)); the
        margin is the largest any pair may have (geom margins, explicit pairs, the override)."""
        margins = [float(model.geom_margin.max(initial=0.0))]
        if model.npair:
            margins.append(float(model.pair_margin.max()))
        if model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_OVERRIDE:
            margins.append(float(model.opt.o_margin))
        a, o = np.flatnonzero(arm), np.flatnonzero(touchable)
        types = model.geom_type[o]
        kind = np.where(types == mujoco.mjtGeom.mjGEOM_PLANE, PLANE, BOX)
        kind[np.isin(types, [mujoco.mjtGeom.mjGEOM_HFIELD, mujoco.mjtGeom.mjGEOM_SDF])] = ANY
        if np.any(model.geom_rbound[a] <= 0):
            kind[:] = ANY  # an arm geom without a bounding sphere
        aabb, rbound = model.geom_aabb, model.geom_rbound
        return cls(a, aabb[a].copy(), rbound[a].copy(), o, kind.astype(np.int64), aabb[o].copy(),
                   rbound[o].copy(), np.array([max(margins) + SLACK]))  # fmt: skip


def kernels() -> dict[str, Callable[..., object]]:
    """The compiled functions of :mod:`studio.sim.sweep_kernels` (machine code cached on disk):
    ``clear(arm xpos, arm xmat, xpos, xmat, *bounds)``, the bound test on the geom frames (ngeom, 3) and
    (ngeom, 9) of the arm's geoms and of the touchable ones (True: no contact of the arm is possible), and
    the loop ``sweep`` (:meth:`CompiledSweep._part`): for each system i = part, part + parts, ..., rows
    ``rows[start[i]:, i]`` in turn; ``found[i]`` is the first row in contact, or -1, ``passes[i]`` its
    collision passes. Imported on first use."""
    with _LOCK:
        if "sweep" not in _COMPILED:
            from studio.sim import sweep_kernels  # imports numba (0.3 s): only when the first sweep runs

            _COMPILED.update(clear=sweep_kernels.clear, sweep=sweep_kernels.sweep)
    return _COMPILED  # type: ignore[return-value]


FRAMES = ("xpos", "xquat", "xmat", "xipos", "ximat", "xanchor", "xaxis", "geom_xpos", "geom_xmat",
          "site_xpos", "site_xmat")  # fmt: skip
"""What ``mj_kinematics`` writes per body, joint, geom and site: copied from the kinematic chain's
``MjData`` to the model's before a collision pass (the chain's bodies, joints, geoms and sites come first
in the model, :func:`leads`)."""
THREADS = max(1, min(4, os.cpu_count() or 1))
"""Threads one sweep's systems are shared among, each on its own ``MjData`` (the loop runs without the
GIL): the cores, at most 4."""
_POOLS: dict[int, ThreadPoolExecutor] = {}


def _workers(count: int) -> ThreadPoolExecutor:
    """The process's ``count`` threads that run the parts of sweeps beyond the caller's own."""
    with _LOCK:
        if count not in _POOLS:
            _POOLS[count] = ThreadPoolExecutor(count, thread_name_prefix="sweep")
        return _POOLS[count]


def _forget_workers() -> None:
    """In a forked child: the parent's sweep threads do not run there, so the child starts its own."""
    _POOLS.clear()


os.register_at_fork(after_in_child=_forget_workers)


def leads(chain: mujoco.MjModel, model: mujoco.MjModel) -> bool:
    """Whether ``chain``'s bodies, joints, geoms and sites are the first of ``model``'s, with the same names
    and places and the same joints: then ``mj_kinematics`` gives them the same frames, bit for bit, and
    :class:`CompiledSweep` may run the kinematics of ``chain`` in place of ``model``'s (:data:`FRAMES`)."""
    if chain.nq != model.nq or chain.njnt != model.njnt or not np.array_equal(chain.qpos0, model.qpos0):
        return False
    for kind, fields in _PLACES.items():
        n = getattr(chain, kind)
        names = [mujoco.mj_id2name(m, _OBJECTS[kind], i) for m in (chain, model) for i in range(n)]
        if names[:n] != names[n:] or any(
            not np.array_equal(getattr(chain, f), getattr(model, f)[:n]) for f in fields
        ):
            return False
    return True


_OBJECTS = {"nbody": mujoco.mjtObj.mjOBJ_BODY, "njnt": mujoco.mjtObj.mjOBJ_JOINT,
            "ngeom": mujoco.mjtObj.mjOBJ_GEOM, "nsite": mujoco.mjtObj.mjOBJ_SITE}  # fmt: skip
_PLACES = {
    "nbody": ("body_parentid", "body_mocapid", "body_jntadr", "body_jntnum", "body_geomadr", "body_geomnum",
              "body_pos", "body_quat", "body_ipos", "body_iquat", "body_sameframe"),
    "njnt": ("jnt_type", "jnt_bodyid", "jnt_qposadr", "jnt_pos", "jnt_axis"),
    "ngeom": ("geom_bodyid", "geom_pos", "geom_quat", "geom_sameframe"),
    "nsite": ("site_bodyid", "site_pos", "site_quat", "site_sameframe"),
}  # fmt: skip
"""What places a body, joint, geom or site in ``mj_kinematics`` (:func:`leads`): each frame is computed from
its parent's and these alone."""


class CompiledSweep:
    """The compiled posture-by-posture loop over one ``MjData`` of ``model`` and, with ``threads`` > 1, as
    many copies: a batch's systems are dealt out in turn among them and swept at once in threads.

    Parameters
    ----------
    model, data : MjModel, MjData
    first : int
        Address in qpos of the first of the arm's joints, which are contiguous.
    site : int
        The hand site.
    bounds : Bounds
        Of the bound test before each collision pass.
    threads : int, optional
        Threads (and ``MjData``) a batch of several systems is shared among; 1: the caller's thread only.
        Default :data:`THREADS`, read when the sweep is built.
    chain : MjModel, optional
        The arm's kinematic chain, whose kinematics run at each posture in place of ``model``'s; it must
        lead ``model`` (:func:`leads`). Default: ``model``'s own.

    Attributes
    ----------
    passes : np.ndarray
        The collision passes of each system (N,) in the last :meth:`run`.
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, first: int, site: int, bounds: Bounds,
        threads: int | None = None, chain: mujoco.MjModel | None = None,
    ):  # fmt: skip
        threads = THREADS if threads is None else threads
        if threads < 1:
            raise ValueError(f"threads: {threads}, expected >= 1")
        if chain is not None and not leads(chain, model):
            raise ValueError("chain: its bodies, joints, geoms and sites are not the first of model's")
        self._kernel = kernels()["sweep"]
        library = _library()
        self._functions = (library.mj_kinematics, library.mj_collision)
        self._model, self._first = model, first
        self._chain = model if chain is None else chain
        self._datas = [data] + [mujoco.MjData(model) for _ in range(threads - 1)]
        self._chains = [d if chain is None else mujoco.MjData(chain) for d in self._datas]
        self._views = [
            (c.qpos, d.qpos, c.site_xpos[site], ncon_view(d), tuple(getattr(c, f) for f in FRAMES),
             tuple(getattr(d, f) for f in FRAMES), c.geom_xpos, c.geom_xmat, d.geom_xpos, d.geom_xmat)
            for c, d in zip(self._chains, self._datas, strict=True)
        ]  # fmt: skip
        self._bounds = bounds.arrays()
        self.passes = np.zeros(0, dtype=np.int64)

    def run(self, rows: np.ndarray, test: np.ndarray, hands: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Put the arm of each system i at ``rows[start[i]:, i]`` (S, N, n) in turn, writing the hand
        positions into ``hands`` (S, N, 3), with a collision pass where ``test`` (S,) holds (and the bound
        test leaves a pair); stop a system at its first pass that finds a contact. Returns that row for each
        system (N,) (its hand is not written), or -1. Each system is swept alone on an ``MjData`` holding
        ``data``'s other joints and objects, so the result does not depend on the threads."""
        found = np.empty(rows.shape[1], dtype=np.int64)
        self.passes = np.zeros(rows.shape[1], dtype=np.int64)
        parts = min(len(self._datas), rows.shape[1])
        if parts == 1:
            self._part(0, 1, rows, test, hands, start, found)
            return found
        data = self._datas[0]
        for copy in self._datas[1:parts]:
            copy.qpos[:], copy.mocap_pos[:], copy.mocap_quat[:] = data.qpos, data.mocap_pos, data.mocap_quat
        pool = _workers(len(self._datas) - 1)
        others = [pool.submit(self._part, k, parts, rows, test, hands, start, found) for k in range(1, parts)]
        self._part(0, parts, rows, test, hands, start, found)
        for other in others:
            other.result()
        return found

    def _part(self, part: int, parts: int, rows: np.ndarray, test: np.ndarray, hands: np.ndarray,
              start: np.ndarray, found: np.ndarray) -> None:  # fmt: skip
        """Sweep the systems part, part + parts, ... on ``MjData`` number ``part`` (and its chain's)."""
        qpos, model_qpos, site, ncon, *frames = self._views[part]
        self._kernel(
            *self._functions, self._model._address, self._datas[part]._address, self._chain._address,
            self._chains[part]._address, qpos, model_qpos, self._first, rows, test, start, part, parts, site,
            ncon, hands, found, self.passes, *frames, *self._bounds,
        )  # fmt: skip
