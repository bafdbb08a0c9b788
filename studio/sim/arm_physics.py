"""The arm's physics cut from the world's model, for playing batches of trajectories (thesis 4.6, 5.3).

:class:`ArmPhysics` compiles a copy of the :class:`studio.sim.world.World`'s model in which the robot's other
limbs (every subtree hanging off the bodies that carry the arm, such as the other arm and the head) are
welded where the home pose puts them: their joints and servos go, their bodies stay with their masses and
colliding geoms, so that the arm, the torso joint that carries it and everything the arm may touch (the
table, the objects, the robot's own torso, head and other arm) keep their physics. The visual geoms go too.
With the robot's base fixed and the other limbs servoed at home, they barely move in the whole world, and
the arm plays as it does there (measured in ``tests/test_physics_cut.py``) at a fraction of the cost per
``mj_step``; :meth:`ArmPhysics.play` rolls a batch of trajectories in one call of MuJoCo's ``rollout``.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from studio.exceptions import RobotError
from studio.sim.contacts import Contacts
from studio.sim.playback import STATE, Playback, Player
from studio.sim.sampler import TIMESTEP
from studio.sim.scene import arm_bodies
from studio.sim.tracking import control_schedule, sampled_hand, sampled_steps

if TYPE_CHECKING:
    from studio.sim.robot import Arm

THREADS = max(1, min(2, os.cpu_count() or 1))
"""Threads of a batch's rollout (the studio's machine has two cores; a process pool's worker sets 1); each
trajectory is stepped alone on one thread's ``MjData``, so the results are the same with any number."""

_WIDTH = {int(mujoco.mjtJoint.mjJNT_FREE): (7, 6), int(mujoco.mjtJoint.mjJNT_BALL): (4, 3)}
"""(qpos, dof) sizes of the joint types that have more than one (hinges and slides have one of each)."""


class ArmPhysics:
    """The arm's physics model (see the module) and its :class:`Player`.

    Parameters
    ----------
    spec, model : MjSpec, MjModel
        The world's spec (its sensors of :func:`studio.sim.playback.add_sensors` included) and its model.
    arm : Arm
        The played arm (``joint_names``, ``hand_site``).
    home : ndarray (nq,)
        The robot's home pose; the welded limbs must be at the model's reference pose there.
    objects : list of str
        The scene's object names.
    threads : int, optional
        Threads of a batch's rollout (:class:`Player`); default :data:`THREADS`, read when it is built.
    """

    def __init__(
        self, spec: mujoco.MjSpec, model: mujoco.MjModel, arm: Arm, home: np.ndarray, objects: list[str],
        threads: int | None = None,
    ) -> None:  # fmt: skip
        cut, welded, self._ctrl = _cut(spec, arm.joint_names[0])
        at = _qpos(model, welded)
        if not np.allclose(home[at], model.qpos0[at]):
            raise RobotError(
                "robot: the limbs off the arm are welded at their reference pose, not home", field="robot"
            )
        self.model = m = cut
        kept = [m.joint(j).name for j in range(m.njnt)]
        self._qpos = (_qpos(m, kept), _qpos(model, kept))
        self._dof = (_dof(m, kept), _dof(model, kept))
        joints = [m.joint(n).id for n in arm.joint_names]
        self._arm_qpos, self._arm_dof = m.jnt_qposadr[joints], m.jnt_dofadr[joints]
        self._actuator = np.array(
            [next(a for a in range(m.nu) if m.actuator_trnid[a, 0] == j) for j in joints], dtype=int
        )
        self._site = m.site(arm.hand_site).id
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], m.body_rootid[m.jnt_bodyid])
        self._contacts = Contacts(m, collides & np.isin(m.geom_bodyid, arm_bodies(m, arm.joint_names[0])),
                                  touchable, objects)  # fmt: skip
        self._player = Player(m, THREADS if threads is None else threads)
        self._data, self._probe = mujoco.MjData(m), mujoco.MjData(m)
        self._limits = (np.asarray(arm.lower, float), np.asarray(arm.upper, float))

    def play(self, data: mujoco.MjData, trajectories: list[np.ndarray], dt: float) -> list[Playback]:
        """Play each joint trajectory (T_i, n) [rad], sampled every ``dt`` [s] and inside the joint limits,
        as :meth:`studio.sim.world.World.playback` would from the world's state ``data`` (left as it is):
        the arm at rest at the first row (``np.clip``-ed to the joint limits), then ctrl interpolated at
        500 Hz. Trajectories with the same number of steps run in one rollout call."""
        played: list[Playback | None] = [None] * len(trajectories)
        groups: dict[int, list[int]] = {}
        for i, q in enumerate(trajectories):
            groups.setdefault(round((len(q) - 1) * dt / TIMESTEP), []).append(i)
        for group in groups.values():
            states, sensed = self._player.rollout(*self.inputs(data, [trajectories[i] for i in group], dt))
            for k, i in enumerate(group):
                played[i] = self._playback(trajectories[i], dt, states[k], sensed[k])
        return played  # type: ignore[return-value]

    def inputs(
        self, data: mujoco.MjData, trajectories: list[np.ndarray], dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rollout's starts (N, nstate), controls (N, S, ncontrol) and warmstart (nv,) that :meth:`play`
        makes of N trajectories with the same number of steps S, from the world's state ``data``."""
        m, mine = self.model, self._data
        mujoco.mj_resetData(m, mine)
        mine.qpos[self._qpos[0]], mine.qvel[self._dof[0]] = data.qpos[self._qpos[1]], data.qvel[self._dof[1]]
        mine.mocap_pos[:], mine.mocap_quat[:] = data.mocap_pos, data.mocap_quat
        mine.ctrl[:], mine.time = data.ctrl[self._ctrl], data.time
        starts, ctrl = np.empty((len(trajectories), mujoco.mj_stateSize(m, STATE))), []
        for k, q in enumerate(trajectories):
            mine.qpos[self._arm_qpos] = mine.ctrl[self._actuator] = np.clip(q[0], *self._limits)
            mine.qvel[self._arm_dof] = 0.0
            mujoco.mj_getState(m, mine, starts[k], STATE)
            ctrl.append(control_schedule(mine.ctrl, self._actuator, q, dt))
        return starts, self._player.controls(np.stack(ctrl), mine), data.qacc_warmstart[self._dof[1]]

    def _playback(self, q: np.ndarray, dt: float, states: np.ndarray, sensed: np.ndarray) -> Playback:
        """The :class:`Playback` of trajectory ``q`` from its rollout's ``states`` and ``sensed``."""
        m, probe, n = self.model, self._probe, len(sensed)
        probe.qpos[:] = states[-1, 1 : 1 + m.nq]
        mujoco.mj_kinematics(m, probe)
        samples = sampled_steps(len(q), dt, n)
        hand = sampled_hand(self._player, sensed, samples, n, probe.site_xpos[self._site].copy())
        onsets, name = self._player.onsets(sensed), self._contacts.geom_name
        contacts = [(i * TIMESTEP, name(arm), name(other)) for i, arm, other in onsets]
        return Playback(
            t=np.arange(len(hand)) * dt,
            joint_angles=states[np.concatenate([[0], samples])][:, 1 + self._arm_qpos],
            hand_path=hand,
            contacts=contacts,
            collided=bool(contacts),
            collided_with=tuple(sorted({self._contacts.owner(o) for _, _, o in onsets})),
        )


def _cut(spec: mujoco.MjSpec, first_joint: str) -> tuple[mujoco.MjModel, list[str], np.ndarray]:
    """``spec`` compiled with the limbs off the arm's carriers welded (see the module), the names of the
    joints that welding removed, and the world's ids of the actuators kept (in the cut model's order)."""
    spec = spec.copy()
    first = spec.joint(first_joint).parent
    carriers, body = [], first.parent
    while body.name != spec.worldbody.name:
        carriers.append(body)
        body = body.parent
    if any(j.type == mujoco.mjtJoint.mjJNT_FREE for b in carriers for j in b.joints):
        raise RobotError("robot: the arm's physics model needs a fixed base", field="robot")
    kept = {first.name, *(b.name for b in carriers)}
    limbs = [child for body in carriers for child in body.bodies if child.name not in kept]
    welded = [j.name for limb in limbs for b in _subtree(limb) for j in b.joints]
    for joint in list(spec.joints):
        if joint.name in welded:
            spec.delete(joint)
    actuators = list(spec.actuators)
    kept_actuators = np.array([a for a, act in enumerate(actuators) if act.target not in welded], dtype=int)
    for actuator in actuators:
        if actuator.target in welded:
            spec.delete(actuator)
    for geom in list(spec.geoms):
        if geom.contype == 0 and geom.conaffinity == 0:
            spec.delete(geom)
    for key in list(spec.keys):
        spec.delete(key)
    try:
        return spec.compile(), welded, kept_actuators
    except ValueError as error:
        raise RobotError(f"robot: the arm's physics model: {error}", field="robot") from None


def _subtree(body: mujoco.MjsBody) -> list[mujoco.MjsBody]:
    return [body, *(b for child in body.bodies for b in _subtree(child))]


def _qpos(model: mujoco.MjModel, joints: list[str]) -> np.ndarray:
    """The qpos indices of ``joints`` (names) in ``model``."""
    return _indices(model, joints, model.jnt_qposadr, 0)


def _dof(model: mujoco.MjModel, joints: list[str]) -> np.ndarray:
    """The dof indices of ``joints`` (names) in ``model``."""
    return _indices(model, joints, model.jnt_dofadr, 1)


def _indices(model: mujoco.MjModel, joints: list[str], address: np.ndarray, which: int) -> np.ndarray:
    ids = [model.joint(name).id for name in joints]
    parts = [address[j] + np.arange(_WIDTH.get(int(model.jnt_type[j]), (1, 1))[which]) for j in ids]
    return np.concatenate(parts).astype(int) if parts else np.zeros(0, int)
