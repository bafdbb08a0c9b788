"""Recording a kinesthetic demonstration: what the robot's encoders gave (table 3.1), sampled at 100 Hz.

A :class:`Sampler` reads one :class:`~studio.sim.world.World`'s ``MjData`` every :data:`RECORD_EVERY`
physics steps, from the thread that owns the world, and turns the samples into a
:class:`~studio.demos.demonstration.Demonstration`.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from studio.demos.demonstration import Demonstration

TIMESTEP = 0.002
"""Physics time step [s] (500 Hz)."""
RECORD_EVERY = 5
"""Physics steps per recorded sample (100 Hz)."""


class Sampler:
    """Samples of one arm of ``model`` in ``data``: time, joint angles and speeds, hand, gripper, objects.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    qpos_adr, dof : ndarray of shape (n,)
        qpos addresses and dof indices of the arm's joints.
    site : int
        Id of the hand site.
    mocap : dict of str to int
        Mocap index of each object, by name.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        qpos_adr: np.ndarray,
        dof: np.ndarray,
        site: int,
        mocap: dict[str, int],
    ) -> None:
        self.model, self.data = model, data
        self._qpos, self._dof, self._site, self._mocap = qpos_adr, dof, site, mocap
        self._samples: list[tuple] = []
        self._steps = 0

    def start(self, closed: bool) -> None:
        """Start a new recording (t = 0 now) with its first sample."""
        self._samples, self._steps = [], 0
        self.sample(closed)

    def step(self, closed: bool) -> None:
        """Count one physics step; sample every :data:`RECORD_EVERY`."""
        self._steps += 1
        if self._steps % RECORD_EVERY == 0:
            self.sample(closed)

    def sample(self, closed: bool) -> None:
        d = self.data
        mujoco.mj_kinematics(self.model, d)
        objects = tuple(d.mocap_pos[i].copy() for i in self._mocap.values())
        self._samples.append(
            (
                self._steps * TIMESTEP,
                d.qpos[self._qpos].copy(),
                d.qvel[self._dof].copy(),
                d.site_xpos[self._site].copy(),
                float(closed),
                objects,
            )
        )

    def demonstration(
        self, joint_names: tuple[str, ...], robot: str, arm: str, meta: dict[str, Any] | None = None
    ) -> Demonstration:
        """The samples so far as a :class:`Demonstration` (``meta`` added to its metadata)."""
        t, q, dq, x, h, objects = (list(column) for column in zip(*self._samples, strict=True))
        return Demonstration(
            t=np.array(t),
            joint_names=tuple(joint_names),
            joint_angles=np.array(q),
            joint_velocities=np.array(dq),
            hand_path=np.array(x),
            gripper=np.array(h),
            objects={name: np.array([o[i] for o in objects]) for i, name in enumerate(self._mocap)},
            robot=robot,
            arm=arm,
            meta={"source": "sim", "rate_hz": 1.0 / (RECORD_EVERY * TIMESTEP), "timestep": TIMESTEP,
                  **(meta or {})},
        )  # fmt: skip
