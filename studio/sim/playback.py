"""Playing joint trajectories on the simulated arm in one call of MuJoCo's ``rollout`` (thesis 4.6, 5.3).

The world's model carries a framepos sensor on the hand and, for each pair of an arm geom and a colliding
geom outside the robot, a contact sensor counting that pair's contacts (:func:`add_sensors`).
:class:`Player` runs the physics steps in C, one trajectory or a batch of them (in threads), and reads the
states and sensors back; the contact onsets are the steps at which a pair's count leaves zero. The result
equals calling ``mj_step`` once per step and reading ``MjData.contact`` after each.

Only :mod:`studio.sim.world` and :mod:`studio.sim.arm_physics` use this module, on their own ``MjData``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from studio.exceptions import RobotError

HAND_SENSOR = "hand_position"
"""The framepos sensor of the arm's hand site."""
CONTROL = int(
    mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
)
"""What the rollout sets before each step: ctrl, and the objects' poses (held where they are)."""
STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
"""The state a rollout starts from and returns after each step."""
_CONTACT = mujoco.mjtSensor.mjSENS_CONTACT
_GEOM = mujoco.mjtObj.mjOBJ_GEOM


@dataclass(frozen=True, eq=False)
class Playback:
    """A joint trajectory tracked by the simulated arm.

    Attributes: ``t`` (T,) [s]; ``joint_angles`` (T, n) measured [rad]; ``hand_path`` (T, 3) [m];
    ``contacts``: each contact onset as (t, arm geom, other geom); ``collided``: whether the arm touched an
    object or the table; ``collided_with``: object names (or ``"table"``) touched.
    """

    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    contacts: list[tuple[float, str, str]]
    collided: bool
    collided_with: tuple[str, ...]


def add_sensors(spec: mujoco.MjSpec, base: mujoco.MjModel, first_joint: str, hand_site: str) -> None:
    """Add to ``spec`` the hand's framepos sensor and one contact sensor (count of contacts found) for each
    pair of an arm geom (of the subtree of ``first_joint``'s body in the robot's model ``base``) and a geom
    outside the robot (the world body's own geoms, such as the floor, and each subtree under it that is not
    the robot) that may collide by their masks."""
    first = spec.body(base.body(int(base.jnt_bodyid[base.joint(first_joint).id])).name)
    robot_roots = {base.body(int(r)).name for r in base.body_rootid[base.jnt_bodyid]}
    spec.add_sensor(
        name=HAND_SENSOR, type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=hand_site,
    )  # fmt: skip
    outside = list(spec.worldbody.geoms)
    for body in spec.worldbody.bodies:
        if body.name not in robot_roots:
            outside += _subtree_geoms(body)
    for mine in _subtree_geoms(first):
        for other in outside:
            if not (mine.contype & other.conaffinity or other.contype & mine.conaffinity):
                continue
            if not (mine.name and other.name):
                raise RobotError(
                    "robot: the arm's colliding geoms and those it may touch need names (contact sensors)",
                    field="robot",
                )
            spec.add_sensor(
                name=f"contact_{mine.name}_{other.name}", type=_CONTACT, objtype=_GEOM, objname=mine.name,
                reftype=_GEOM, refname=other.name,
                intprm=[1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND), 0, 1],
            )  # fmt: skip


def _subtree_geoms(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    """The geoms of ``body`` and its descendants that collide (a contype or conaffinity bit)."""
    geoms = [g for g in body.geoms if g.contype or g.conaffinity]
    for child in body.bodies:
        geoms += _subtree_geoms(child)
    return geoms


class Player:
    """MuJoCo's rollout over a model that has the sensors of :func:`add_sensors`.

    Parameters
    ----------
    model : MjModel
    threads : int
        Threads of a batch's rollout (:meth:`rollout`); 1 runs it on the calling thread. Each trajectory is
        stepped alone on one ``MjData``, so the results do not depend on it.
    """

    def __init__(self, model: mujoco.MjModel, threads: int = 1) -> None:
        self.model = model
        s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, HAND_SENSOR)
        self._hand = slice(int(model.sensor_adr[s]), int(model.sensor_adr[s] + model.sensor_dim[s]))
        pairs = np.flatnonzero((model.sensor_type == _CONTACT) & (model.sensor_objtype == _GEOM))
        mine, other = model.sensor_objid[pairs], model.sensor_refid[pairs]
        order = np.lexsort((np.maximum(mine, other), np.minimum(mine, other)))  # pairs by geom ids
        self._pairs = model.sensor_adr[pairs][order]
        self._geoms = np.column_stack([mine, other])[order]
        self._rollout = rollout.Rollout(nthread=0 if threads <= 1 else threads)
        self._datas = [mujoco.MjData(model) for _ in range(max(1, threads))]
        self._state_size = mujoco.mj_stateSize(model, STATE)
        self._control_size = mujoco.mj_stateSize(model, CONTROL)

    def controls(self, ctrl: np.ndarray, data: mujoco.MjData) -> np.ndarray:
        """The rollout's controls (..., ncontrol) of ``ctrl`` (..., nu), the objects held where ``data`` has
        them."""
        controls = np.empty((*ctrl.shape[:-1], self._control_size))
        controls[..., : self.model.nu] = ctrl
        controls[..., self.model.nu :] = np.concatenate([data.mocap_pos.ravel(), data.mocap_quat.ravel()])
        return controls

    def rollout(
        self, starts: np.ndarray, controls: np.ndarray, warmstart: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step each of N systems from its state ``starts`` (N, nstate) once per row of its ``controls``
        (N, S, ncontrol), from ``warmstart`` (nv,). Returns the states (N, S+1, nstate: the start, then after
        each step) and the sensor readings of each step (N, S, nsensordata), which ``mj_step`` takes on the
        state the step starts from."""
        n, steps = controls.shape[:2]
        states = np.empty((n, steps + 1, self._state_size))
        states[:, 0] = starts
        after, sensed = self._rollout.rollout(
            self.model, self._datas, starts, controls, control_spec=CONTROL,
            initial_warmstart=np.tile(warmstart, (n, 1)),
        )  # fmt: skip
        states[:, 1:] = after
        return states, sensed

    def run(self, data: mujoco.MjData, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step ``data`` once per row of ``ctrl`` (S, nu), the objects held where they are, and leave it at
        the end. Returns the states (S+1, nstate) and sensor readings (S, nsensordata) of :meth:`rollout`."""
        m = self.model
        start = np.empty(self._state_size)
        mujoco.mj_getState(m, data, start, STATE)
        states, sensed = self.rollout(start[None], self.controls(ctrl, data)[None], data.qacc_warmstart)
        mujoco.mj_setState(m, data, states[0, -1], STATE)
        data.ctrl[:] = ctrl[-1]
        return states[0], sensed[0]

    def hand(self, sensed: np.ndarray) -> np.ndarray:
        """The hand positions (S, 3) [m] at the start of each step, from :meth:`run`'s sensor readings."""
        return sensed[:, self._hand]

    def onsets(self, sensed: np.ndarray) -> list[tuple[int, int, int]]:
        """The contact onsets over one system's steps (sensor readings (S, nsensordata)): (step, from 1, arm
        geom, other geom) when a pair of an arm geom and a touchable geom starts touching, in step order
        (pairs by geom ids within a step)."""
        found = sensed[:, self._pairs] > 0
        found[1:] &= ~found[:-1]
        steps, pairs = np.nonzero(found)
        geoms = self._geoms[pairs].tolist()
        return [(i + 1, mine, other) for i, (mine, other) in zip(steps.tolist(), geoms, strict=True)]
