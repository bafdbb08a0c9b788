"""Building a :class:`~studio.sim.world.World`'s MuJoCo model: the robot's scene file, the table's objects
as mocap bodies, the playback sensors, and the indices of the arm's actuators and gripper."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from studio.exceptions import RobotError
from studio.sim.playback import add_sensors
from studio.sim.sampler import TIMESTEP
from studio.sim.scene import Scene, add_to_spec, robot_collision_geoms


def compile_world(robot: Any, arm: Any, scene: Scene) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    """The spec and compiled model of ``robot``'s scene file with ``scene``'s objects colliding with the
    robot, a :data:`TIMESTEP` step and the sensors of ``arm`` (:func:`studio.sim.playback.add_sensors`)."""
    spec = mujoco.MjSpec.from_file(str(robot.scene_file))
    base = robot.mj_model
    robot_geoms = robot_collision_geoms(base)
    add_to_spec(
        scene,
        spec,
        contype=int(np.bitwise_or.reduce(base.geom_conaffinity[robot_geoms])),
        conaffinity=int(np.bitwise_or.reduce(base.geom_contype[robot_geoms])),
    )
    spec.option.timestep = TIMESTEP
    add_sensors(spec, base, arm.joint_names[0], arm.hand_site)
    try:
        return spec, spec.compile()
    except ValueError as error:
        raise RobotError(f"file {robot.scene_file}: {error}", field="robot") from None


def actuator_of(model: mujoco.MjModel, joint: int, robot: str) -> int:
    """The position actuator of ``joint`` (:class:`RobotError` naming the joint when it has none)."""
    for a in range(model.nu):
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == joint:
            return a
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    raise RobotError(f"robot {robot}: joint {name} has no position actuator", field="robot")


def gripper(model: mujoco.MjModel, robot: str, arm: Any) -> tuple[int, float, float] | None:
    """The gripper's actuator and its open and closed commands [rad], None for an arm without one."""
    if arm.gripper_joint is None:
        return None
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, arm.gripper_joint)
    low, high = model.jnt_range[g]
    # HOAP: right gripper -60 deg = open, left -60 deg = closed; Robota II opens at its lower limit.
    opened, closed = (high, low) if (robot.startswith("hoap") and arm.side == "left") else (low, high)
    return actuator_of(model, g, robot), float(opened), float(closed)
