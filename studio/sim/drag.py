"""Kinesthetic drag of a simulated arm: damped-least-squares IK on the commanded configuration, grab spring.

The hand pulls the arm in one of two ways. By its hand: :class:`DragIK` moves the commanded configuration
q_cmd (never the measured one, which would ratchet down under gravity) toward the drag target, rate-limited
to the joint speed limits and kept inside the joint limits, and position actuators track it. By a link:
:func:`apply_grab_spring` pulls the grabbed point with a spring. Both work on the ``MjData`` of a
:class:`studio.sim.world.World`, from the thread that owns it. When the arm has come to rest short of the
target, :func:`why_short` says why: a contact, the target out of reach, or a joint at its limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

SPEED_FRACTION = 0.7
"""Share of each joint's speed limit the drag IK may command, leaving room for the servo's overshoot."""
DAMPING = 0.02
"""Damping lambda of the least-squares IK [m]."""
LIMIT_MARGIN = 0.01
"""q_cmd stays this far inside the joint limits [rad], so the servo never presses the arm onto a stop."""
LIMIT_TIME = 0.05
"""Time constant [s] of q_cmd approaching a joint limit (there its speed is distance / LIMIT_TIME)."""
REST_GAIN = 2.0
"""Rate [1/s] at which the null space of the hand draws q_cmd toward the arm's rest posture (3.30, 3.32)."""


class DragIK:
    """Damped-least-squares IK of one arm's hand site, on a kinematic shadow of the commanded configuration.

    Parameters
    ----------
    model : mujoco.MjModel
    site : int
        Id of the hand site.
    qpos_adr, dof : ndarray of shape (n,)
        qpos addresses and dof indices of the arm's joints.
    lower, upper : ndarray of shape (n,)
        Joint limits [rad]; q_cmd stays LIMIT_MARGIN inside them.
    rest : ndarray of shape (n,)
        Rest posture [rad] the null space is drawn toward.
    velocity_limit : ndarray of shape (n,)
        Joint speed limits [rad/s]; q_cmd moves at most SPEED_FRACTION of them.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site: int,
        qpos_adr: np.ndarray,
        dof: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        rest: np.ndarray,
        velocity_limit: np.ndarray,
    ) -> None:
        self.model = model
        self._shadow = mujoco.MjData(model)
        self._site, self._qpos, self._dof = site, qpos_adr, dof
        self._limits = (lower + LIMIT_MARGIN, upper - LIMIT_MARGIN)
        self._rest = rest
        self._speed = SPEED_FRACTION * velocity_limit

    def step(self, qpos: np.ndarray, q_cmd: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
        """The next q_cmd: one step from ``q_cmd`` toward ``target`` [m], other joints at ``qpos``.

        dq = J+ (x* - x(q_cmd)) + (I - J+ J) k (q_rest - q_cmd) dt with the damped pseudo-inverse
        J+ = J^T (J J^T + lambda^2 I)^-1 on the kinematic shadow (3.30 with g of (3.32)), scaled so that
        |dq_i| <= SPEED_FRACTION * v_max,i * dt; toward a limit a joint moves at most its distance to it over
        LIMIT_TIME, and q_cmd is clipped to [lower, upper] shrunk by LIMIT_MARGIN.
        """
        m, s = self.model, self._shadow
        s.qpos[:] = qpos
        s.qpos[self._qpos] = q_cmd
        mujoco.mj_kinematics(m, s)
        mujoco.mj_comPos(m, s)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, s, jacp, None, self._site)
        J = jacp[:, self._dof]  # (3, n)
        error = target - s.site_xpos[self._site]
        J_pinv = J.T @ np.linalg.inv(J @ J.T + DAMPING**2 * np.eye(3))  # (n, 3)
        null_space = np.eye(len(q_cmd)) - J_pinv @ J  # (n, n)
        dq = J_pinv @ error + null_space @ (self._rest - q_cmd) * (REST_GAIN * dt)
        dq /= max(1.0, float(np.max(np.abs(dq) / (self._speed * dt))))
        lower, upper = self._limits
        rate = dt / LIMIT_TIME  # slow down on approaching a limit, so the servo does not overshoot it
        dq = np.clip(dq, np.minimum(0.0, (lower - q_cmd) * rate), np.maximum(0.0, (upper - q_cmd) * rate))
        return np.clip(q_cmd + dq, lower, upper)


def apply_grab_spring(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, local: np.ndarray, target: np.ndarray
) -> None:
    """Set ``data.qfrc_applied`` to the spring pulling point ``local`` of ``body`` toward ``target`` [m].

    F = -k m (p - target) - sqrt(k) m v at the grabbed point p (world frame), with k MuJoCo's mouse-spring
    stiffness and m the body's effective mass, applied with ``mj_applyFT``.
    """
    data.qfrc_applied[:] = 0.0
    point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ local
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, point, body)
    k, mass = model.vis.map.stiffness, 1.0 / model.body_invweight0[body, 0]
    force = -k * mass * (point - target) - np.sqrt(k) * mass * (jacp @ data.qvel)
    mujoco.mj_applyFT(model, data, force, np.zeros(3), point, body, data.qfrc_applied)


FOLLOW_TOLERANCE = 0.01
"""The hand followed the drag when it rests this close to the target [m]."""
REACH_FRACTION = 0.97
"""A target farther from the shoulder than this share of the arm's length is out of reach."""


@dataclass(frozen=True)
class Follow:
    """How well the hand followed a drag once the arm came to rest.

    Attributes
    ----------
    gap : float
        Distance from the hand to the drag target [m].
    reason : {"contact", "reach", "joint limit"} or None
        Why the hand stopped short, None when it got within :data:`FOLLOW_TOLERANCE`.
    detail : tuple of str
        What it touches (object names, "table", or robot body names), or the joints at a limit.
    """

    gap: float
    reason: str | None
    detail: tuple[str, ...] = ()


def arm_length(model: mujoco.MjModel, data: mujoco.MjData, joints: np.ndarray, site: int) -> float:
    """Length of the arm [m]: the sum of the distances between its successive joint axes' anchors and the
    hand site, in ``data``'s posture (the links' lengths do not depend on it)."""
    points = np.vstack([data.xanchor[joints], data.site_xpos[site][None]])
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def why_short(
    gap: float, touching: tuple[str, ...], distance: float, length: float, at_limit: tuple[str, ...]
) -> Follow:
    """The reason the hand rests ``gap`` [m] from the target: touching something, the target
    ``distance`` [m] from the shoulder beyond :data:`REACH_FRACTION` of the arm's ``length``, or joints
    ``at_limit``; a gap with none of these is a posture the arm cannot take (reach)."""
    if gap < FOLLOW_TOLERANCE:
        return Follow(gap, None)
    if touching:
        return Follow(gap, "contact", touching)
    if distance > REACH_FRACTION * length or not at_limit:
        return Follow(gap, "reach")
    return Follow(gap, "joint limit", at_limit)


def at_limits(
    q_cmd: np.ndarray, lower: np.ndarray, upper: np.ndarray, names: tuple[str, ...]
) -> tuple[str, ...]:
    """The joints whose commanded angle stands at a limit (within :data:`LIMIT_MARGIN` and 1 mrad)."""
    near = (q_cmd <= lower + LIMIT_MARGIN + 1e-3) | (q_cmd >= upper - LIMIT_MARGIN - 1e-3)
    return tuple(n for n, at in zip(names, near, strict=True) if at)


def pull(
    model: mujoco.MjModel, data: mujoco.MjData, grab: tuple, dof: np.ndarray, qpos_adr: np.ndarray,
    actuator: np.ndarray,
) -> None:  # fmt: skip
    """Grab mode: the spring of :func:`apply_grab_spring` at the grabbed point ``grab`` (body, local
    point, target), gravity compensated on the arm's ``dof``, its ``actuator`` only damping."""
    apply_grab_spring(model, data, *grab)
    data.qfrc_applied[dof] += data.qfrc_bias[dof]
    data.ctrl[actuator] = data.qpos[qpos_adr]
