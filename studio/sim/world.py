"""The kinesthetic-teaching world: a simulated arm that a hand drags through a demonstration (thesis 4.6).

The arm behaves as a back-drivable arm pulled by its hand: a drag target moves, and the drag IK of
:mod:`studio.sim.drag` moves the commanded configuration q_cmd toward it; MuJoCo position actuators track
ctrl = q_cmd at 500 Hz physics. Arm, hand, table, boxes and obstacles collide, so an obstacle stops the hand.
In grab-a-link mode the grab spring of :mod:`studio.sim.drag` pulls the grabbed point while the arm is
gravity-compensated and its actuators only damp. Recording samples what the robot's encoders gave
(table 3.1) at 100 Hz.

Only this module and the helpers it calls (:mod:`~studio.sim.drag`, :mod:`~studio.sim.playback`,
:mod:`~studio.sim.sampler`, :mod:`~studio.sim.contacts`, :mod:`~studio.sim.arm_physics`, which reads it)
touch ``MjData``; :mod:`~studio.sim.assembly` builds the model. A :class:`World` is owned by one thread:
call it from that thread only.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import numpy.typing as npt

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput, SceneError
from studio.sim.arm_physics import ArmPhysics
from studio.sim.assembly import actuator_of, compile_world, gripper
from studio.sim.contacts import Contacts
from studio.sim.drag import DragIK, Follow, arm_length, at_limits, pull, why_short
from studio.sim.inputs import finite as _finite
from studio.sim.inputs import joint_trajectory as joint_trajectory_input
from studio.sim.playback import Playback, Player
from studio.sim.robot import load_robot
from studio.sim.sampler import RECORD_EVERY, TIMESTEP, Sampler
from studio.sim.scene import Scene, arm_bodies, body_name, place
from studio.sim.tracking import control_schedule, sampled_hand, sampled_steps

__all__ = ["RECORD_EVERY", "TIMESTEP", "World"]


class World:
    """A robot arm, its table and the scene's objects in MuJoCo, driven like a person's hand would.

    A World holds the only ``MjData`` of its model and is owned by one thread: every call must come from it
    (a UI or API thread hands commands to that thread, e.g. through a queue).

    Parameters
    ----------
    robot_name : str
        A name in ``studio.sim.robot.ROBOTS``.
    arm : {"left", "right"}
        The arm the hand drags.
    scene : Scene or None
        Objects on the table; validated and snapped with :func:`studio.sim.scene.place`.
    """

    def __init__(self, robot_name: str = "hoap3", arm: str = "right", scene: Scene | None = None) -> None:
        self.robot = load_robot(robot_name)
        self.arm = self.robot.arm(arm)
        self.scene = place(scene if scene is not None else Scene(), self.robot)
        self.spec, self.model = compile_world(self.robot, self.arm, self.scene)
        """The MjSpec compiled into :attr:`model` (read it; :class:`studio.sim.arm_collision.ArmCollision`
        copies it)."""
        m = self.model
        self.data = mujoco.MjData(m)
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.arm.joint_names]
        self._qpos = m.jnt_qposadr[joints]
        self._dof = m.jnt_dofadr[joints]
        self._actuator = np.array([actuator_of(m, j, self.robot.name) for j in joints])
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, self.arm.hand_site)
        self._limits = (np.asarray(self.arm.lower, float), np.asarray(self.arm.upper, float))
        rest, speed = np.asarray(self.arm.rest), np.asarray(self.arm.velocity_limit)
        self._drag = DragIK(m, self._site, self._qpos, self._dof, *self._limits, rest, speed)
        self._gripper = gripper(m, self.robot.name, self.arm)
        self._mocap = {o.name: m.body_mocapid[self._body(body_name(o.name))] for o in self.scene}
        self._sampler = Sampler(m, self.data, self._qpos, self._dof, self._site, self._mocap)
        self._joints = np.asarray(joints)
        bodies = arm_bodies(m, self.arm.joint_names[0])
        self.arm_bodies = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies)
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        self._arm_geom = collides & np.isin(m.geom_bodyid, bodies)
        self._touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], m.body_rootid[m.jnt_bodyid])
        self._player = Player(m)
        self._physics: ArmPhysics | None = None
        self._contacts = Contacts(m, self._arm_geom, self._touchable, list(self._mocap))
        self.reset()
        self._length = arm_length(m, self.data, self._joints, self._site)
        self._contacts.check_clear(self.data)  # an object overlapping the robot at first

    def rearrange(self, scene: Scene) -> None:
        """Put the objects at ``scene``'s positions and reset, as a new ``World(robot, arm, scene)`` would,
        without recompiling: ``scene`` must have this world's :attr:`Scene.geometry`.

        Raises :class:`SceneError` (the world left as it was) if an object then overlaps the robot.
        """
        placed = place(scene, self.robot)
        if placed.geometry != self.scene.geometry:
            raise InvalidInput(
                "scene: rearrange keeps the objects' names, kinds and sizes; build a new World otherwise",
                field="scene",
            )
        previous, self.scene = self.scene, placed
        self.reset()
        try:
            self._contacts.check_clear(self.data)  # an object overlapping the robot at first
        except SceneError:
            self.scene = previous
            self.reset()
            raise

    def _body(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)

    # --- state -------------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Home pose, hand open, no grab, no recording, time 0."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[: len(self.robot.home)] = self.robot.home
        for a in range(m.nu):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                d.ctrl[a] = d.qpos[m.jnt_qposadr[m.actuator_trnid[a, 0]]]
        for o in self.scene:
            d.mocap_pos[self._mocap[o.name]] = o.position
        self._grab: tuple[int, np.ndarray, np.ndarray] | None = None
        self._recording = False
        self._closed = False
        self.set_gripper(False)
        self.set_joint_positions(d.qpos[self._qpos])

    def set_joint_positions(self, q: npt.ArrayLike) -> None:
        """Set the arm at ``q`` [rad] at rest, command it there and aim the drag target at the hand."""
        q = _finite(q, "q", (len(self._qpos),))
        lower, upper = self._limits
        if np.any(q < lower - 1e-9) or np.any(q > upper + 1e-9):
            raise InvalidInput(
                f"q: {q.tolist()} outside the joint limits [{lower.tolist()}, {upper.tolist()}]", field="q"
            )
        self.data.qpos[self._qpos] = q
        self.data.qvel[self._dof] = 0.0
        self._q_cmd = q.copy()
        self.data.ctrl[self._actuator] = q
        mujoco.mj_forward(self.model, self.data)
        self._target = self.data.site_xpos[self._site].copy()

    def joint_positions(self) -> np.ndarray:
        """Measured arm joint angles [rad], shape (n,)."""
        return self.data.qpos[self._qpos].copy()

    def joint_velocities(self) -> np.ndarray:
        """Measured arm joint speeds [rad/s], shape (n,)."""
        return self.data.qvel[self._dof].copy()

    def commanded_positions(self) -> np.ndarray:
        """The commanded configuration q_cmd [rad], shape (n,)."""
        return self._q_cmd.copy()

    def hand_position(self) -> np.ndarray:
        """Hand site position in the world frame [m], shape (3,)."""
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self._site].copy()

    def body_poses(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Every named body's world position (3,) and quaternion (4,, wxyz), for rendering."""
        mujoco.mj_kinematics(self.model, self.data)
        m, d = self.model, self.data
        names = (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody))
        return {n: (d.xpos[b].copy(), d.xquat[b].copy()) for b, n in enumerate(names, start=1) if n}

    def arm_contacts(self) -> list[tuple[str, str]]:
        """Current contacts of the dragged arm with anything but itself: (arm geom, other geom) names."""
        name = self._contacts.geom_name
        return [(name(mine), name(other)) for mine, other in self._contacts.arm_pairs(self.data)]

    def follow_report(self) -> Follow:
        """How far the hand rests from the drag target, and why (:func:`studio.sim.drag.why_short`): what
        the arm touches, the target's distance from the shoulder against the arm's length, joints whose
        q_cmd is at a limit."""
        hand, shoulder = self.hand_position(), self.data.xanchor[self._joints[0]]
        return why_short(
            float(np.linalg.norm(self._target - hand)), self._contacts.touched(self.data),
            float(np.linalg.norm(self._target - shoulder)), self._length,
            at_limits(self._q_cmd, *self._limits, self.arm.joint_names),
        )  # fmt: skip

    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
        return float(self.data.time)

    # --- commands ----------------------------------------------------------------------------------------

    def set_target(self, position: npt.ArrayLike) -> None:
        """Move the drag target (or, in grab mode, the grab target) to ``position`` [m] (world frame)."""
        target = _finite(position, "target", (3,))
        if self._grab is not None:
            self._grab = (self._grab[0], self._grab[1], target)
        else:
            self._target = target

    def set_gripper(self, closed: bool) -> None:
        """Command the hand closed (h = 1) or open (h = 0)."""
        self._closed = bool(closed)
        if self._gripper is not None:
            actuator, opened, shut = self._gripper
            self.data.ctrl[actuator] = shut if self._closed else opened

    def set_object_position(self, name: str, position: npt.ArrayLike) -> None:
        """Move object ``name`` to ``position`` (validated like the scene; resting kinds snap onto the table).

        The object is a mocap body: it moves at once, also during a run, without recompiling the model.
        """
        if name not in self._mocap:
            raise InvalidInput(f"name: object {name!r} not in the scene {list(self._mocap)}", field="name")
        self.scene = place(self.scene.moved(name, _finite(position, "position", (3,))), self.robot)
        self.data.mocap_pos[self._mocap[name]] = self.scene[name].position

    def grab(self, body_name: str, point_world: npt.ArrayLike) -> None:
        """Grab arm body ``body_name`` at ``point_world``; :meth:`set_target` then pulls that point."""
        if body_name not in self.arm_bodies:
            raise InvalidInput(
                f"body_name: {body_name!r}, expected one of {self.arm_bodies}", field="body_name"
            )
        point = _finite(point_world, "point_world", (3,))
        mujoco.mj_kinematics(self.model, self.data)
        b = self._body(body_name)
        local = self.data.xmat[b].reshape(3, 3).T @ (point - self.data.xpos[b])
        self._grab = (b, local, point)

    def release(self) -> None:
        """End grab mode: the arm holds where it is and the drag target moves to the hand."""
        self._grab = None
        self._q_cmd = self.data.qpos[self._qpos].copy()
        self._target = self.hand_position()

    # --- stepping ----------------------------------------------------------------------------------------

    def ik_step(self, dt: float = TIMESTEP) -> None:
        """One step of q_cmd toward the drag target (:meth:`studio.sim.drag.DragIK.step`); ctrl follows it."""
        self._q_cmd = self._drag.step(self.data.qpos, self._q_cmd, self._target, dt)
        self.data.ctrl[self._actuator] = self._q_cmd

    def step(self, duration: float) -> None:
        """Advance the physics by ``duration`` [s] (rounded to 2 ms steps), following the target."""
        if not np.isfinite(duration) or not 0 <= duration <= 600:
            raise InvalidInput(f"duration: {duration!r}, expected a number in [0, 600] s", field="duration")
        for _ in range(round(duration / TIMESTEP)):
            if self._grab is not None:
                pull(self.model, self.data, self._grab, self._dof, self._qpos, self._actuator)
            else:
                self.data.qfrc_applied[:] = 0.0
                self.ik_step()
            self._physics_step()

    def _physics_step(self) -> None:
        mujoco.mj_step(self.model, self.data)
        if self._recording:
            self._sampler.step(self._closed)

    # --- recording and playback ----------------------------------------------------------------------------

    def start_recording(self) -> None:
        """Start sampling at 100 Hz (t = 0 now)."""
        self._recording = True
        self._sampler.start(self._closed)

    def stop_recording(self, meta: dict | None = None) -> Demonstration:
        """Stop sampling and return the :class:`Demonstration` (``meta`` is added to its metadata)."""
        if not self._recording:
            raise InvalidInput("recording: not started; call start_recording() first", field="recording")
        self._recording = False
        return self._sampler.demonstration(self.arm.joint_names, self.robot.name, self.arm.side, meta)

    def playback(self, joint_trajectory: npt.ArrayLike, dt: float) -> Playback:
        """Track ``joint_trajectory`` (T, n) sampled every ``dt`` [s] with the actuators, from its first row.

        ctrl is interpolated linearly between samples at 500 Hz. Contacts between the arm's geoms and the
        objects or the table are reported at their onset. The steps run in one call of MuJoCo's rollout
        (:class:`studio.sim.playback.Player`), equal to stepping ``mj_step`` one at a time.
        """
        lower, upper = self._limits
        q = joint_trajectory_input(joint_trajectory, dt, lower, upper, TIMESTEP)
        self._grab = None
        self.data.qfrc_applied[:] = 0.0
        self.set_joint_positions(np.clip(q[0], lower, upper))
        d = self.data
        ctrl = control_schedule(d.ctrl, self._actuator, q, dt)
        states, sensed = self._player.run(d, ctrl)
        samples = sampled_steps(len(q), dt, len(ctrl))
        hand = sampled_hand(self._player, sensed, samples, len(ctrl), self.hand_position())
        onsets, name = self._player.onsets(sensed), self._contacts.geom_name
        contacts = [(i * TIMESTEP, name(mine), name(other)) for i, mine, other in onsets]
        self._q_cmd = q[-1].copy()
        self._target = self.hand_position()
        return Playback(
            t=np.arange(len(hand)) * dt,
            joint_angles=states[np.concatenate([[0], samples])][:, 1:][:, self._qpos],
            hand_path=hand,
            contacts=contacts,
            collided=bool(contacts),
            collided_with=tuple(sorted({self._contacts.owner(o) for _, _, o in onsets})),
        )

    def playback_batch(self, joint_trajectories: Sequence[npt.ArrayLike], dt: float) -> list[Playback]:
        """:meth:`playback` of each trajectory from the world's present state, on the arm's physics model
        (:class:`studio.sim.arm_physics.ArmPhysics`, compiled at the first call) in one rollout call per
        trajectory length, the world left as it is: each result is that of the trajectory alone, equal to
        :meth:`playback`'s to the tolerance that ``tests/test_physics_cut.py`` measures."""
        lower, upper = self._limits
        q = [joint_trajectory_input(j, dt, lower, upper, TIMESTEP) for j in joint_trajectories]
        if self._physics is None:
            self._physics = ArmPhysics(self.spec, self.model, self.arm, self.robot.home, list(self._mocap))
        return self._physics.play(self.data, q, dt)
