"""The kinesthetic-teaching world: a simulated arm that a hand drags through a demonstration (thesis 4.6).

The arm behaves as a back-drivable arm pulled by its hand: a drag target moves, and the drag IK of
:mod:`studio.sim.drag` moves the commanded configuration q_cmd toward it; MuJoCo position actuators track
ctrl = q_cmd at 500 Hz physics. Arm, hand, table, boxes and obstacles collide, so an obstacle stops the hand.
In grab-a-link mode the grab spring of :mod:`studio.sim.drag` pulls the grabbed point while the arm is
gravity-compensated and its actuators only damp. Recording samples what the robot's encoders gave
(table 3.1) at 100 Hz.

Only this module (and :mod:`studio.sim.drag` and :mod:`studio.sim.playback`, which World calls) touches
``MjData``. A :class:`World` is owned by one thread: call it from that thread only.
"""

from __future__ import annotations

import mujoco
import numpy as np
import numpy.typing as npt

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput, RobotError, SceneError
from studio.sim.drag import DragIK, apply_grab_spring
from studio.sim.playback import Playback, Player, add_sensors
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, add_to_spec, arm_bodies, body_name, place, robot_collision_geoms

TIMESTEP = 0.002
"""Physics time step [s] (500 Hz)."""
RECORD_EVERY = 5
"""Physics steps per recorded sample (100 Hz)."""


def _finite(value: npt.ArrayLike, name: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name}: {value!r} is not numeric", field=name) from None
    if array.shape != shape:
        raise InvalidInput(f"{name}: shape {array.shape}, expected {shape}", field=name)
    if not np.all(np.isfinite(array)):
        raise InvalidInput(f"{name}: non-finite value in {array.tolist()}", field=name)
    return array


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
        spec = mujoco.MjSpec.from_file(str(self.robot.scene_file))
        base = self.robot.mj_model
        robot_geoms = robot_collision_geoms(base)
        add_to_spec(
            self.scene,
            spec,
            contype=int(np.bitwise_or.reduce(base.geom_conaffinity[robot_geoms])),
            conaffinity=int(np.bitwise_or.reduce(base.geom_contype[robot_geoms])),
        )
        spec.option.timestep = TIMESTEP
        add_sensors(spec, base, self.arm.joint_names[0], self.arm.hand_site)
        try:
            self.model = spec.compile()
        except ValueError as error:
            raise RobotError(f"file {self.robot.scene_file}: {error}", field="robot") from None
        self.spec = spec
        """The MjSpec compiled into :attr:`model` (read it; :class:`studio.sim.arm_collision.ArmCollision`
        copies it)."""
        m = self.model
        self.data = mujoco.MjData(m)
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.arm.joint_names]
        self._qpos = m.jnt_qposadr[joints]
        self._dof = m.jnt_dofadr[joints]
        self._actuator = np.array([self._actuator_of(j) for j in joints])
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, self.arm.hand_site)
        self._limits = (np.asarray(self.arm.lower, float), np.asarray(self.arm.upper, float))
        self._drag = DragIK(
            m,
            self._site,
            self._qpos,
            self._dof,
            *self._limits,
            rest=np.asarray(self.arm.rest, float),
            velocity_limit=np.asarray(self.arm.velocity_limit, float),
        )
        self._gripper = None
        if self.arm.gripper_joint is not None:
            g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, self.arm.gripper_joint)
            low, high = m.jnt_range[g]
            # HOAP: right gripper -60 deg = open, left -60 deg = closed; Robota II opens at its lower limit.
            opened, closed = (
                (high, low) if (self.robot.name.startswith("hoap") and arm == "left") else (low, high)
            )
            self._gripper = (self._actuator_of(g), opened, closed)
        self._mocap = {o.name: m.body_mocapid[self._body(body_name(o.name))] for o in self.scene}
        bodies = arm_bodies(m, self.arm.joint_names[0])
        self.arm_bodies = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies)
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        self._arm_geom = collides & np.isin(m.geom_bodyid, bodies)
        self._touchable = collides & ~np.isin(m.body_rootid[m.geom_bodyid], m.body_rootid[m.jnt_bodyid])
        self._player = Player(m, self._arm_geom, self._touchable)
        self.reset()
        self._check_clear()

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
            self._check_clear()
        except SceneError:
            self.scene = previous
            self.reset()
            raise

    def _check_clear(self) -> None:
        """Raise :class:`SceneError` if an object overlaps the robot at the initial pose."""
        m, d = self.model, self.data
        owner = {m.body_mocapid.tolist().index(i): n for n, i in self._mocap.items()}
        for g1, g2 in d.contact.geom[: d.ncon]:
            for mine, other in ((g1, g2), (g2, g1)):
                if m.geom_bodyid[other] in owner and not self._touchable[mine]:
                    body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[mine])
                    raise SceneError(
                        f"position: object {owner[m.geom_bodyid[other]]!r} overlaps the robot ({body}) "
                        "at its initial pose",
                        field="position",
                    )

    def _body(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)

    def _actuator_of(self, joint: int) -> int:
        m = self.model
        for a in range(m.nu):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_trnid[a, 0] == joint:
                return a
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, joint)
        raise RobotError(f"robot {self.robot.name}: joint {name} has no position actuator", field="robot")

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
        self._recording: list[tuple] | None = None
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
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        pairs = []
        for g1, g2 in d.contact.geom[: d.ncon]:
            for mine, other in ((g1, g2), (g2, g1)):
                if self._arm_geom[mine] and not self._arm_geom[other]:
                    pairs.append((self._geom_name(mine), self._geom_name(other)))
        return pairs

    def _geom_name(self, geom: int) -> str:
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, int(geom)) or f"geom{int(geom)}"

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

    def _pull(self) -> None:
        """Grab mode: spring at the grabbed point, gravity compensation, actuators only damp."""
        d = self.data
        apply_grab_spring(self.model, d, *self._grab)
        d.qfrc_applied[self._dof] += d.qfrc_bias[self._dof]
        d.ctrl[self._actuator] = d.qpos[self._qpos]

    def step(self, duration: float) -> None:
        """Advance the physics by ``duration`` [s] (rounded to 2 ms steps), following the target."""
        if not np.isfinite(duration) or not 0 <= duration <= 600:
            raise InvalidInput(f"duration: {duration!r}, expected a number in [0, 600] s", field="duration")
        for _ in range(round(duration / TIMESTEP)):
            if self._grab is not None:
                self._pull()
            else:
                self.data.qfrc_applied[:] = 0.0
                self.ik_step()
            self._physics_step()

    def _physics_step(self) -> None:
        mujoco.mj_step(self.model, self.data)
        if self._recording is not None:
            self._steps += 1
            if self._steps % RECORD_EVERY == 0:
                self._sample()

    # --- recording and playback ----------------------------------------------------------------------------

    def _sample(self) -> None:
        d = self.data
        mujoco.mj_kinematics(self.model, d)
        objects = tuple(d.mocap_pos[i].copy() for i in self._mocap.values())
        self._recording.append(
            (
                self._steps * TIMESTEP,
                d.qpos[self._qpos].copy(),
                d.qvel[self._dof].copy(),
                d.site_xpos[self._site].copy(),
                float(self._closed),
                objects,
            )
        )

    def start_recording(self) -> None:
        """Start sampling at 100 Hz (t = 0 now)."""
        self._recording, self._steps = [], 0
        self._sample()

    def stop_recording(self, meta: dict | None = None) -> Demonstration:
        """Stop sampling and return the :class:`Demonstration` (``meta`` is added to its metadata)."""
        if self._recording is None:
            raise InvalidInput("recording: not started; call start_recording() first", field="recording")
        samples, self._recording = self._recording, None
        t, q, dq, x, h, objects = (list(column) for column in zip(*samples, strict=True))
        return Demonstration(
            t=np.array(t),
            joint_names=tuple(self.arm.joint_names),
            joint_angles=np.array(q),
            joint_velocities=np.array(dq),
            hand_path=np.array(x),
            gripper=np.array(h),
            objects={name: np.array([o[i] for o in objects]) for i, name in enumerate(self._mocap)},
            robot=self.robot.name,
            arm=self.arm.side,
            meta={
                "source": "sim",
                "rate_hz": 1.0 / (RECORD_EVERY * TIMESTEP),
                "timestep": TIMESTEP,
                **(meta or {}),
            },
        )

    def playback(self, joint_trajectory: npt.ArrayLike, dt: float) -> Playback:
        """Track ``joint_trajectory`` (T, n) sampled every ``dt`` [s] with the actuators, from its first row.

        ctrl is interpolated linearly between samples at 500 Hz. Contacts between the arm's geoms and the
        objects or the table are reported at their onset. The steps run in one call of MuJoCo's rollout
        (:class:`studio.sim.playback.Player`), equal to stepping ``mj_step`` one at a time.
        """
        q = _finite(joint_trajectory, "joint_trajectory", np.shape(joint_trajectory))
        if q.ndim != 2 or q.shape[1] != len(self._qpos) or q.shape[0] < 2:
            raise InvalidInput(
                f"joint_trajectory: shape {q.shape}, expected (T >= 2, {len(self._qpos)})",
                field="joint_trajectory",
            )
        if not np.isfinite(dt) or dt < TIMESTEP:
            raise InvalidInput(f"dt: {dt!r}, expected a number >= {TIMESTEP} s", field="dt")
        lower, upper = self._limits
        if np.any(q < lower - 1e-6) or np.any(q > upper + 1e-6):
            raise InvalidInput("joint_trajectory: outside the joint limits", field="joint_trajectory")
        self._grab = None
        self.data.qfrc_applied[:] = 0.0
        self.set_joint_positions(np.clip(q[0], lower, upper))
        m, d = self.model, self.data
        times = np.arange(len(q)) * dt
        n_physics = round(times[-1] / TIMESTEP)
        taus = np.arange(1, n_physics + 1) * TIMESTEP
        ctrl = np.tile(d.ctrl, (n_physics, 1))
        ctrl[:, self._actuator] = np.column_stack([np.interp(taus, times, column) for column in q.T])
        states, sensed = self._player.run(d, ctrl)
        samples = np.unique(np.round(times / TIMESTEP).astype(int))
        samples = samples[(samples >= 1) & (samples <= n_physics)]
        hand = np.empty((len(samples) + 1, 3))
        hand[0] = self._player.hand(sensed[:1])[0]
        hand[1:][samples < n_physics] = self._player.hand(sensed[samples[samples < n_physics]])
        if len(samples) and samples[-1] == n_physics:
            hand[-1] = self.hand_position()
        owners = {int(self._body(body_name(n))): n for n in self._mocap}
        onsets = self._player.onsets(states, sensed, d)
        contacts = [
            (i * TIMESTEP, self._geom_name(mine), self._geom_name(other)) for i, mine, other in onsets
        ]
        self._q_cmd = q[-1].copy()
        self._target = self.hand_position()
        return Playback(
            t=times[: len(hand)],
            joint_angles=states[np.concatenate([[0], samples])][:, 1:][:, self._qpos],
            hand_path=hand,
            contacts=contacts,
            collided=bool(contacts),
            collided_with=tuple(sorted({owners.get(int(m.geom_bodyid[o]), "table") for _, _, o in onsets})),
        )
