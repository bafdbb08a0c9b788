"""The inner loop of :meth:`studio.sim.arm_collision.ArmCollision.sweep`, compiled (thesis 4.6, 5.3).

A numba loop (numba: BSD-2-Clause) calls MuJoCo's own ``mj_kinematics`` and ``mj_collision`` from its C
library (the one the ``mujoco`` bindings load) on the ``MjData``'s memory: per posture it writes the joint
angles, runs the kinematics, copies the hand site and, where asked, runs the collision pass and reads the
contact count, without going back to Python. The result equals the same calls made one by one from
Python. numba is imported, and the loop compiled (or read from numba's cache), on first use.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
import threading
from collections.abc import Callable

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


def _sweep_kernel() -> Callable[..., int]:
    """The compiled loop ``kernel(mj_kinematics, mj_collision, model address, data address, qpos, first,
    rows, test, site, ncon, hands, start) -> index of the first row in contact, or -1`` (machine code
    cached on disk)."""
    with _LOCK:
        if "sweep" not in _COMPILED:
            import numba  # 0.3 s to import: only when the first sweep runs

            @numba.njit(cache=True, nogil=True)
            def sweep(kinematics, collision, model, data, qpos, first, rows, test, site, ncon, hands, start):
                n = rows.shape[1]
                for j in range(start, rows.shape[0]):
                    for k in range(n):
                        qpos[first + k] = rows[j, k]
                    kinematics(model, data)
                    if test[j]:
                        collision(model, data)
                        if ncon[0] > 0:
                            return j
                    for k in range(3):
                        hands[j, k] = site[k]
                return -1

            _COMPILED["sweep"] = sweep
    return _COMPILED["sweep"]  # type: ignore[return-value]


class CompiledSweep:
    """The compiled posture-by-posture loop over one ``MjData`` of ``model``.

    Parameters
    ----------
    model, data : MjModel, MjData
    first : int
        Address in qpos of the first of the arm's joints, which are contiguous.
    site : int
        The hand site.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, first: int, site: int) -> None:
        self._kernel = _sweep_kernel()
        library = _library()
        self._functions = (library.mj_kinematics, library.mj_collision)
        self._model, self._data = model, data
        self._qpos, self._site, self._first = data.qpos, data.site_xpos[site], first
        self._ncon = ncon_view(data)

    def run(self, rows: np.ndarray, test: np.ndarray, hands: np.ndarray, start: int) -> int | None:
        """Put the arm at ``rows[start:]`` (S, n) in turn, writing the hand positions into ``hands`` (S, 3),
        with a collision pass where ``test`` (S,) holds; stop at the first pass that finds a contact and
        return its row (that row's hand is not written), or None."""
        found = self._kernel(
            *self._functions, self._model._address, self._data._address, self._qpos, self._first, rows,
            test, self._site, self._ncon, hands, start,
        )  # fmt: skip
        return None if found < 0 else int(found)
