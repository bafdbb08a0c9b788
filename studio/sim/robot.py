"""Robot models: the MuJoCo scene for simulation and Pinocchio chains for the arms' kinematics.

Each robot lives in ``robots/<name>/`` (MuJoCo Menagerie layout): ``<name>.xml`` holds the robot only and is
read by both MuJoCo and Pinocchio; ``scene.xml`` includes it and adds the floor, a light and the table. An
:class:`Arm` is the chain of the 4 positioning joints the thesis controls (three shoulder joints and the
elbow, section 3.2), every other joint locked at the ``home`` keyframe, so that the hand position and the
Jacobian ``J`` of ``x_dot = J(theta) theta_dot`` (3.1) come from a small reduced model.
"""

from __future__ import annotations

import threading
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from studio.exceptions import ResourceMissing, RobotError
from studio.resources import resource_dir, resource_path

if TYPE_CHECKING:
    import pinocchio as pin

ROBOTS: tuple[str, ...] = ("hoap3", "hoap2", "robota2")
ROBOTS_DIR = resource_path("robots")
"""The robot models: ``studio/_robots`` in an installed package, ``robots/`` in a checkout."""
SIDES: dict[str, str] = {"left": "l", "right": "r"}

# Per robot: the arm's positioning joints, its extra (wrist) joints and its gripper, without the side prefix.
_ARM_JOINTS: dict[str, tuple[tuple[str, ...], tuple[str, ...], str]] = {
    "hoap3": (("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow"), ("wrist_yaw",), "gripper"),
    "hoap2": (("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow"), (), "gripper"),
    "robota2": (
        ("shoulder_flexion", "shoulder_abduction", "humeral_rotation", "elbow"),
        ("wrist_rotation", "wrist_flexion"),
        "gripper",
    ),
}
_VELOCITY_LIMIT = "velocity_limit/"


def _check_name(name: str) -> None:
    if name not in ROBOTS:
        raise RobotError(f"robot {name!r} is unknown; available robots: {', '.join(ROBOTS)}", field="robot")


@cache
def load_robot(name: str) -> Robot:
    """Load a robot of ``robots/`` by name, once per process.

    Parameters
    ----------
    name : str
        One of :data:`ROBOTS`.

    Raises
    ------
    RobotError
        If the name is unknown (the message lists the available robots) or a model file cannot be loaded.
    """
    _check_name(name)
    return Robot(name)


def _load_mujoco(path: Path, field: str) -> mujoco.MjModel:
    if not path.is_file():
        raise RobotError(f"MJCF file {path} does not exist", field=field)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, RuntimeError) as err:
        raise RobotError(f"MJCF file {path} cannot be loaded by MuJoCo: {err}", field=field) from err


def _load_pinocchio(path: Path) -> pin.Model:
    import pinocchio as pin  # 0.1-0.2 s to import: with the first robot, not at the server's start-up

    try:
        return pin.buildModelFromMJCF(str(path))
    except (ValueError, RuntimeError, IndexError) as err:
        raise RobotError(
            f"MJCF file {path} cannot be loaded by Pinocchio: {err}", field="robot_file"
        ) from err


def _installed_folder(name: str) -> Path:
    """``robots/<name>/`` of this installation; :class:`ResourceMissing` (HTTP 500) if a file is absent."""
    folder = resource_dir("robots") / name
    for file in (f"{name}.xml", "scene.xml"):
        if not (folder / file).is_file():
            raise ResourceMissing(f"this installation of RbD Studio lacks the robot model {folder / file}")
    return folder


class Robot:
    """A robot of ``robots/``: MuJoCo scene model, Pinocchio model, arms, keyframes and table.

    Parameters
    ----------
    name : str
        One of :data:`ROBOTS`; it selects the arms' joint names.
    folder : Path, optional
        Folder holding ``<name>.xml`` and ``scene.xml``; ``robots/<name>/`` by default.

    Attributes
    ----------
    robot_file, scene_file : Path
        ``<folder>/<name>.xml`` (robot only) and ``<folder>/scene.xml`` (includes the robot file).
    joint_names : tuple of str
        Every joint of the robot, in ``qpos`` order (the same in MuJoCo and Pinocchio).
    mj_model : mujoco.MjModel
        Compiled from ``scene_file`` (robot, floor, light, table).
    pin_model : pinocchio.Model
        Built from ``robot_file``, with the joint speed limits of its ``<custom>`` section [rad/s].
    home, rest : np.ndarray
        The ``home`` and ``rest`` keyframes, ``(nq,)`` [rad].
    table_height : float
        Height of the table top in the world frame [m].
    table_bounds : tuple
        ``((xmin, xmax), (ymin, ymax))`` of the table top in the world frame [m].
    """

    def __init__(self, name: str, folder: Path | None = None) -> None:
        _check_name(name)
        folder = _installed_folder(name) if folder is None else Path(folder)
        self.name = name
        self.robot_file = folder / f"{name}.xml"
        self.scene_file = folder / "scene.xml"
        robot_mj = _load_mujoco(self.robot_file, "robot_file")
        self.mj_model = _load_mujoco(self.scene_file, "scene_file")
        self.pin_model = _load_pinocchio(self.robot_file)
        self.joint_names: tuple[str, ...] = tuple(robot_mj.joint(i).name for i in range(robot_mj.njnt))
        if tuple(self.pin_model.names[1:]) != self.joint_names:
            raise RobotError(
                f"MJCF file {self.robot_file}: MuJoCo and Pinocchio joints differ", field="robot_file"
            )
        self._copy_velocity_limits(robot_mj)
        self.home = self._keyframe(robot_mj, "home")
        self.rest = self._keyframe(robot_mj, "rest")
        self.table_height, self.table_bounds = self._table()
        self.arms: dict[str, Arm] = {side: Arm(self, side) for side in SIDES}

    def arm(self, side: str) -> Arm:
        """The ``"left"`` or ``"right"`` arm; :class:`RobotError` names the accepted sides otherwise."""
        if side not in self.arms:
            raise RobotError(f"arm {side!r} is unknown; accepted sides: {', '.join(SIDES)}", field="arm")
        return self.arms[side]

    def _copy_velocity_limits(self, model: mujoco.MjModel) -> None:
        for joint in self.joint_names:
            key = _VELOCITY_LIMIT + joint
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, key) < 0:
                raise RobotError(
                    f"MJCF file {self.robot_file} has no <numeric name={key!r}>", field="robot_file"
                )
            idx_v = self.pin_model.joints[self.pin_model.getJointId(joint)].idx_v
            limit = model.numeric(key).data[0]
            self.pin_model.velocityLimit[idx_v] = limit
            self.pin_model.upperVelocityLimit[idx_v] = limit
            self.pin_model.lowerVelocityLimit[idx_v] = -limit

    def _keyframe(self, model: mujoco.MjModel, key: str) -> np.ndarray:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key) < 0:
            raise RobotError(f"MJCF file {self.robot_file} has no keyframe {key!r}", field="robot_file")
        qpos = model.key(key).qpos.copy()
        qpos.setflags(write=False)
        return qpos

    def _table(self) -> tuple[float, tuple[tuple[float, float], tuple[float, float]]]:
        geom = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "table_top")
        if geom < 0:
            raise RobotError(f"scene file {self.scene_file} has no geom 'table_top'", field="scene_file")
        data = mujoco.MjData(self.mj_model)
        mujoco.mj_kinematics(self.mj_model, data)
        center, half = data.geom_xpos[geom], self.mj_model.geom_size[geom]
        bounds = ((center[0] - half[0], center[0] + half[0]), (center[1] - half[1], center[1] + half[1]))
        return round(float(center[2] + half[2]), 9), tuple(
            (round(float(lo), 9), round(float(hi), 9)) for lo, hi in bounds
        )


def _links(model: mujoco.MjModel, joints: tuple[str, ...]) -> tuple[str, ...]:
    """Names of the bodies whose own joint is one of ``joints``, in tree order."""
    ids = {model.joint(j).id for j in joints}
    return tuple(
        model.body(b).name for b in range(model.nbody) if model.body_jntnum[b] and model.body_jntadr[b] in ids
    )


class Arm:
    """One arm as a kinematic chain of its positioning joints (the other joints locked at ``home``).

    Implements the ``Kinematics`` protocol of :mod:`studio.learn.kinematics`: the hand position ``x(theta)``
    and its Jacobian ``J`` of (3.1), which the pseudo-inverse (3.3) and the damped least squares invert. One
    Arm holds one Pinocchio data buffer: use it from one thread at a time.

    Parameters
    ----------
    robot : Robot
        The robot the arm belongs to.
    side : str
        ``"left"`` or ``"right"``.

    Attributes
    ----------
    joint_names : tuple of str
        The positioning joints, shoulder to elbow; ``q`` of every method follows this order.
    extra_joint_names : tuple of str
        The arm's other joints (wrist), locked at ``home`` in this chain.
    gripper_joint, hand_site : str
        The gripper joint and the hand site (the end effector) of the MJCF file.
    lower, upper, velocity_limit, torque_limit, rest : np.ndarray
        ``(n,)`` joint limits [rad], speed limits [rad/s], torque limits [N m], rest posture [rad].
    shoulder : np.ndarray
        ``(3,)`` position of the first joint in the world frame at ``home`` [m].
    link_names : tuple of str
        The MuJoCo bodies the arm's joints move, shoulder to gripper (for collision and grabbing).
    model, data : pinocchio.Model, pinocchio.Data
        The reduced Pinocchio chain and the calling thread's buffer.
    """

    def __init__(self, robot: Robot, side: str) -> None:
        import pinocchio as pin

        prefix = SIDES[side] + "_"
        joints, extra, gripper = _ARM_JOINTS[robot.name]
        self.robot = robot.name
        self.side = side
        self.joint_names: tuple[str, ...] = tuple(prefix + j for j in joints)
        self.extra_joint_names: tuple[str, ...] = tuple(prefix + j for j in extra)
        self.gripper_joint: str | None = prefix + gripper
        self.hand_site = prefix + "hand"
        self.link_names = _links(
            robot.mj_model, (*self.joint_names, *self.extra_joint_names, self.gripper_joint)
        )
        full = robot.pin_model
        missing = [
            j
            for j in (*self.joint_names, *self.extra_joint_names, self.gripper_joint)
            if not full.existJointName(j)
        ]
        if missing or not full.existFrame(self.hand_site):
            raise RobotError(
                f"MJCF file {robot.robot_file} lacks {', '.join(missing) or self.hand_site} ({side} arm)",
                field="robot_file",
            )
        kept = {full.getJointId(j) for j in self.joint_names}
        locked = [j for j in range(1, full.njoints) if j not in kept]
        self.model = pin.buildReducedModel(full, locked, np.asarray(robot.home))
        self._buffers = threading.local()
        self._frame = self.model.getFrameId(self.hand_site)
        idx_q = [full.joints[full.getJointId(j)].idx_q for j in self.joint_names]
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()
        self.velocity_limit = self.model.velocityLimit.copy()
        self.torque_limit = self.model.effortLimit.copy()
        self.rest = np.asarray(robot.rest)[idx_q].copy()
        full_data = full.createData()
        pin.forwardKinematics(full, full_data, np.asarray(robot.home))
        self.shoulder = full_data.oMi[full.getJointId(self.joint_names[0])].translation.copy()
        for array in (
            self.lower,
            self.upper,
            self.velocity_limit,
            self.torque_limit,
            self.rest,
            self.shoulder,
        ):
            array.setflags(write=False)

    @property
    def data(self) -> pin.Data:
        """The calling thread's Pinocchio data buffer (created on first use)."""
        data = getattr(self._buffers, "data", None)
        if data is None:
            data = self._buffers.data = self.model.createData()
        return data

    @property
    def n(self) -> int:
        """Number of positioning joints."""
        return len(self.joint_names)

    def _check(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise RobotError(
                f"q must have shape ({self.n},) for {self.joint_names}; got {q.shape}", field="q"
            )
        return q

    def hand_position(self, q: np.ndarray) -> np.ndarray:
        """Hand-site position ``x(theta)`` in the world frame [m], ``(3,)``."""
        import pinocchio as pin

        data = self.data
        pin.framesForwardKinematics(self.model, data, self._check(q))
        return data.oMf[self._frame].translation.copy()

    def hand_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Hand-site Jacobian ``J`` of (3.1), world-aligned axes at the hand [m/rad], ``(3, n)``."""
        return self.forward(q)[1]

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand position ``(3,)`` and Jacobian ``(3, n)`` in one kinematics pass."""
        import pinocchio as pin

        data = self.data
        jacobian = pin.computeFrameJacobian(
            self.model, data, self._check(q), self._frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return data.oMf[self._frame].translation.copy(), jacobian[:3].copy()
