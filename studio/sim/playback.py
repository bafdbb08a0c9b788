"""Playing a joint trajectory on the simulated arm in one call of MuJoCo's ``rollout`` (thesis 4.6, 5.3).

The world's model carries a framepos sensor on the hand and, for each body outside the robot, a contact
sensor counting the arm's contacts with it (:func:`add_sensors`). :class:`Player` runs the physics steps in
C and reads the states and sensors back; only at the steps the contact sensors flag are the touching geom
pairs read, by a collision pass on the posture that step started from (the pass ``mj_step`` made). The
result equals calling ``mj_step`` once per step and reading ``MjData.contact`` after each.

Only :mod:`studio.sim.world` uses this module, on its own ``MjData``.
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
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CONTACT = mujoco.mjtSensor.mjSENS_CONTACT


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
    """Add to ``spec`` the hand's framepos sensor and one contact sensor (count of contacts found) between
    the arm (the subtree of ``first_joint``'s body in the robot's model ``base``) and each body outside the
    robot: the world body's own geoms (the floor) and each subtree under it that is not the robot."""
    first = int(base.jnt_bodyid[mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_JOINT, first_joint)])
    robot_roots = {base.body(int(r)).name for r in base.body_rootid[base.jnt_bodyid]}
    spec.add_sensor(
        name=HAND_SENSOR, type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=hand_site,
    )  # fmt: skip
    others = [("world", mujoco.mjtObj.mjOBJ_BODY)] + [
        (b.name, mujoco.mjtObj.mjOBJ_XBODY) for b in spec.worldbody.bodies if b.name not in robot_roots
    ]
    for name, kind in others:
        if not name:
            raise RobotError(
                "robot: every body under the world body needs a name (contact sensors)", field="robot"
            )
        spec.add_sensor(
            name=f"arm_contacts_{name}", type=_CONTACT, objtype=mujoco.mjtObj.mjOBJ_XBODY,
            objname=base.body(first).name, reftype=kind, refname=name,
            intprm=[1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND), 0, 1],
        )  # fmt: skip


class Player:
    """MuJoCo's rollout over a model that has the sensors of :func:`add_sensors`.

    Parameters
    ----------
    model : MjModel
    arm_geom, touchable : ndarray of bool (ngeom,)
        The arm's colliding geoms, and the geoms outside the robot it may touch.
    """

    def __init__(self, model: mujoco.MjModel, arm_geom: np.ndarray, touchable: np.ndarray) -> None:
        self.model = model
        self._arm, self._touchable = arm_geom.tolist(), touchable.tolist()
        s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, HAND_SENSOR)
        self._hand = slice(int(model.sensor_adr[s]), int(model.sensor_adr[s] + model.sensor_dim[s]))
        self._contacts = model.sensor_adr[model.sensor_type == _CONTACT].copy()
        self._rollout = rollout.Rollout(nthread=0)
        self._state_size = mujoco.mj_stateSize(model, _STATE)
        self._control_size = mujoco.mj_stateSize(model, CONTROL)
        self._probe = mujoco.MjData(model)

    def run(self, data: mujoco.MjData, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step ``data`` once per row of ``ctrl`` (S, nu), the objects held where they are, and leave it at
        the end. Returns the states (S+1, nstate: the start, then after each step) and the sensor readings
        of each step (S, nsensordata), which ``mj_step`` takes on the state the step starts from."""
        m, n = self.model, len(ctrl)
        controls = np.empty((1, n, self._control_size))
        controls[0, :, : m.nu] = ctrl
        controls[0, :, m.nu :] = np.concatenate([data.mocap_pos.ravel(), data.mocap_quat.ravel()])
        states = np.empty((n + 1, self._state_size))
        mujoco.mj_getState(m, data, states[0], _STATE)
        after, sensed = self._rollout.rollout(
            m, data, states[:1], controls, control_spec=CONTROL, initial_warmstart=data.qacc_warmstart[None]
        )
        states[1:] = after[0]
        mujoco.mj_setState(m, data, states[-1], _STATE)
        data.ctrl[:] = ctrl[-1]
        return states, sensed[0]

    def hand(self, sensed: np.ndarray) -> np.ndarray:
        """The hand positions (S, 3) [m] at the start of each step, from :meth:`run`'s sensor readings."""
        return sensed[:, self._hand]

    def onsets(
        self, states: np.ndarray, sensed: np.ndarray, data: mujoco.MjData
    ) -> list[tuple[int, int, int]]:
        """The contact onsets over :meth:`run`'s steps: (step, from 1, arm geom, other geom) when a pair of an
        arm geom and a touchable geom starts touching, in step order (pairs by geom ids within a step).
        ``data`` gives the objects' poses."""
        m, probe, arm, touchable = self.model, self._probe, self._arm, self._touchable
        flagged = np.any(sensed[:, self._contacts] > 0, axis=1)
        ends = np.flatnonzero(~flagged[1:] & flagged[:-1]) + 1
        probe.mocap_pos[:], probe.mocap_quat[:] = data.mocap_pos, data.mocap_quat
        onsets, touching = [], set()
        for i in sorted(np.flatnonzero(flagged).tolist() + ends.tolist()):
            hits: set[tuple[int, int]] = set()
            if flagged[i]:
                probe.qpos[:] = states[i, 1 : 1 + m.nq]
                mujoco.mj_kinematics(m, probe)
                mujoco.mj_collision(m, probe)
                hits = {
                    (g1, g2) if g1 < g2 else (g2, g1)
                    for g1, g2 in probe.contact.geom[: probe.ncon].tolist()
                    if (arm[g1] and touchable[g2]) or (arm[g2] and touchable[g1])
                }
            for g1, g2 in sorted(hits - touching):
                onsets.append((i + 1, *((g1, g2) if arm[g1] else (g2, g1))))
            touching = hits
        return onsets
