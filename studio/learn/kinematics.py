"""Arm kinematics on numpy arrays: the protocol the IK uses, a planar chain and the 4-DOF HOAP-3 arm.

The HOAP-3 arm follows the thesis's 4 positioning joints (3.3): shoulder pitch about +y (0 = arm forward along
+x, pi/2 = hanging), shoulder roll about +z (+ moves the arm outward), shoulder yaw about +x along the upper
arm, elbow about +y (- flexes). Both arms turn about these same axes, so the right arm's outward roll is
negative and `mirror_sign` = (1, -1, -1, 1) maps a left posture onto the mirror image (through y = 0) of the
right one.
"""

import math
from collections.abc import Sequence
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput, RobotError

HOAP3_UPPER_ARM = 0.111  # [m] shoulder to elbow
HOAP3_FOREARM = 0.0478 + 0.1232  # [m] elbow to hand point, along the forearm
# Left-arm limits [rad] of pitch, roll (+ outward), yaw, elbow (- flexes): the manual's -91..151, -1..96,
# -91..91, -115..1 deg (specs/robots.md), 1 deg inside as in the simulated robot.
HOAP3_LOWER = np.deg2rad([-90.0, 0.0, -90.0, -114.0])
HOAP3_UPPER = np.deg2rad([150.0, 95.0, 90.0, 0.0])
HOAP3_VELOCITY_LIMIT = np.full(4, 6.0)  # [rad/s]
HOAP_MIRROR_SIGN = np.array([1.0, -1.0, -1.0, 1.0])  # roll and yaw flip sign between the left and right arms


@runtime_checkable
class Kinematics(Protocol):
    """What the IK needs from an arm: limits, a rest posture and the hand's position and Jacobian.

    An arm may also carry ``mirror_sign`` (n,), the per-joint sign mapping a posture onto the mirrored one of
    the opposite arm; HOAP's convention (roll and yaw flip) is assumed when it does not.
    """

    lower: np.ndarray  # (n,) [rad]
    upper: np.ndarray  # (n,) [rad]
    velocity_limit: np.ndarray  # (n,) [rad/s]
    rest: np.ndarray  # (n,) [rad]

    def hand_position(self, q: np.ndarray) -> np.ndarray: ...  # (3,) [m]

    def hand_jacobian(self, q: np.ndarray) -> np.ndarray: ...  # (3, n) [m/rad]

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def _limits(n: int, lower: ArrayLike | None, upper: ArrayLike | None) -> tuple[np.ndarray, np.ndarray]:
    lo = np.full(n, -np.pi) if lower is None else np.asarray(lower, dtype=float).reshape(n)
    hi = np.full(n, np.pi) if upper is None else np.asarray(upper, dtype=float).reshape(n)
    if np.any(lo >= hi):
        raise RobotError(
            f"lower must be below upper for every joint, got lower={lo}, upper={hi}", field="lower"
        )
    return lo, hi


class PlanarChain:
    """An n-link planar chain embedded in 3-D, each joint turning about the plane's normal.

    The angle of link i from the plane's first axis is q_1 + ... + q_i, so the hand is
    ``base + sum_i L_i (cos phi_i e_1 + sin phi_i e_2)``.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths [m], all positive.
    plane : {"xz", "xy"}, default="xz"
        The chain's plane: e_1 = x and e_2 = z or y.
    base : (3,) array-like, default=origin
    lower, upper : (n,) array-like, optional
        Joint limits [rad], default -pi..pi.
    velocity_limit : (n,) array-like, optional
        [rad/s], default 5.
    """

    def __init__(
        self,
        lengths: Sequence[float],
        *,
        plane: Literal["xz", "xy"] = "xz",
        base: ArrayLike = (0.0, 0.0, 0.0),
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        velocity_limit: ArrayLike | None = None,
    ) -> None:
        self.lengths = np.asarray(lengths, dtype=float)
        if self.lengths.ndim != 1 or self.lengths.size == 0 or np.any(self.lengths <= 0):
            raise RobotError(f"lengths must be positive link lengths, got {lengths}", field="lengths")
        if plane not in ("xz", "xy"):
            raise RobotError(f"plane must be 'xz' or 'xy', got {plane!r}", field="plane")
        n = self.lengths.size
        self.base = np.asarray(base, dtype=float).reshape(3)
        self._e1 = np.array([1.0, 0.0, 0.0])
        self._e2 = np.array([0.0, 0.0, 1.0]) if plane == "xz" else np.array([0.0, 1.0, 0.0])
        self.lower, self.upper = _limits(n, lower, upper)
        self.velocity_limit = np.full(n, 5.0) if velocity_limit is None else np.asarray(velocity_limit, float)
        self.rest = 0.5 * (self.lower + self.upper)
        self.mirror_sign = np.ones(n)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand position (3,) and Jacobian (3, n) at the joint angles q (n,)."""
        phi = np.cumsum(q)
        c, s = self.lengths * np.cos(phi), self.lengths * np.sin(phi)
        position = self.base + c.sum() * self._e1 + s.sum() * self._e2
        tail_c, tail_s = np.cumsum(c[::-1])[::-1], np.cumsum(s[::-1])[::-1]  # sums over links i >= j
        jacobian = np.outer(self._e1, -tail_s) + np.outer(self._e2, tail_c)
        return position, jacobian

    def hand_position(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q)[0]

    def hand_jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q)[1]


def _rot_y(c: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([c * v[..., 0] + s * v[..., 2], v[..., 1], -s * v[..., 0] + c * v[..., 2]], axis=-1)


def _rot_z(c: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1], v[..., 2]], axis=-1)


def _hoap_chain(c: Sequence, s: Sequence, l1: float, l2: float) -> tuple[tuple, tuple]:
    """Hand (3 components) and Jacobian (3 rows of 4) of R_y(q1) R_z(q2) [L1 e_x + R_x(q3) R_y(q4) L2 e_x].

    c and s hold cos q_i and sin q_i (floats or arrays of any shape). Column i of the Jacobian is the joint
    axis crossed with the lever from the joint to the hand.
    """
    c1, c2, c3, c4 = c
    s1, s2, s3, s4 = s
    d1 = (c1 * c2, s2, -s1 * c2)  # upper-arm direction R_y R_z e_x
    g0, g1, g2 = c2 * c4 - s2 * s3 * s4, s2 * c4 + c2 * s3 * s4, -c3 * s4  # R_z R_x R_y e_x
    fore = (l2 * (c1 * g0 + s1 * g2), l2 * g1, l2 * (c1 * g2 - s1 * g0))  # elbow to hand
    h = tuple(l1 * d + f for d, f in zip(d1, fore, strict=True))
    a2 = (s1, 0.0 * s1, c1)  # R_y e_z
    a4 = (s1 * s3 - c1 * s2 * c3, c2 * c3, s1 * s2 * c3 + c1 * s3)  # R_y R_z R_x e_y

    def cross(a: tuple, b: tuple) -> tuple:
        return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])

    j1 = (h[2], 0.0 * h[2], -h[0])  # e_y x h
    j2, j3, j4 = cross(a2, h), cross(d1, fore), cross(a4, fore)
    jac = tuple((j1[i], j2[i], j3[i], j4[i]) for i in range(3))
    return h, jac


class Hoap3ArmGeometry:
    """The HOAP-3 arm's 4 positioning joints as a pure-numpy chain, with the geometric IK of (3.5)-(3.17).

    Parameters
    ----------
    side : {"left", "right"}, default="left"
    shoulder : (3,) array-like, default=origin
        Shoulder position [m] in the world frame (x forward, y left, z up).
    upper_arm, forearm : float
        Link lengths [m] L_1 (shoulder-elbow) and L_2 (elbow-hand point).
    lower, upper, velocity_limit : (4,) array-like, optional
        Joint limits [rad] and [rad/s]; default HOAP-3's, mirrored for the right arm.
    """

    def __init__(
        self,
        side: Literal["left", "right"] = "left",
        *,
        shoulder: ArrayLike = (0.0, 0.0, 0.0),
        upper_arm: float = HOAP3_UPPER_ARM,
        forearm: float = HOAP3_FOREARM,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        velocity_limit: ArrayLike | None = None,
    ) -> None:
        if side not in ("left", "right"):
            raise RobotError(f"side must be 'left' or 'right', got {side!r}", field="side")
        if upper_arm <= 0 or forearm <= 0:
            raise RobotError("upper_arm and forearm must be positive lengths [m]", field="upper_arm")
        self.side = side
        self.shoulder = np.asarray(shoulder, dtype=float).reshape(3)
        self.upper_arm, self.forearm = float(upper_arm), float(forearm)
        self.mirror_sign = HOAP_MIRROR_SIGN.copy()
        # A right-arm posture mirrors a left one as q_right = mirror_sign * q_left: so do the limits.
        sign = self.mirror_sign if side == "right" else np.ones(4)
        lo, hi = HOAP3_LOWER * sign, HOAP3_UPPER * sign
        default_lo, default_hi = np.minimum(lo, hi), np.maximum(lo, hi)
        self.lower, self.upper = _limits(
            4, default_lo if lower is None else lower, default_hi if upper is None else upper
        )
        self.velocity_limit = (
            HOAP3_VELOCITY_LIMIT.copy() if velocity_limit is None else np.asarray(velocity_limit)
        )
        self.rest = 0.5 * (self.lower + self.upper)
        self._flip = np.array([1.0, -1.0, 1.0]) if side == "right" else np.ones(3)

    def forward_batch(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand positions (B, 3) and Jacobians (B, 3, 4) for postures q (B, 4) at once."""
        q = np.asarray(q, dtype=float)
        hand, jac = _hoap_chain(np.cos(q.T), np.sin(q.T), self.upper_arm, self.forearm)
        position = np.stack(hand, axis=-1) + self.shoulder
        return position, np.stack([np.stack(row, axis=-1) for row in jac], axis=-2)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand position (3,) and Jacobian (3, 4) at the joint angles q (4,)."""
        q = [float(v) for v in np.asarray(q).reshape(4)]
        cos, sin = [math.cos(v) for v in q], [math.sin(v) for v in q]
        hand, jac = _hoap_chain(cos, sin, self.upper_arm, self.forearm)
        return np.array(hand) + self.shoulder, np.array(jac)

    def hand_position(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q)[0]

    def hand_jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q)[1]

    def elbow_position(self, q: np.ndarray) -> np.ndarray:
        """Elbow position (3,) [m] in the world frame."""
        direction = np.array([np.cos(q[0]) * np.cos(q[1]), np.sin(q[1]), -np.sin(q[0]) * np.cos(q[1])])
        return self.shoulder + self.upper_arm * direction

    def _circle(self, hand: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """Elbow angle, circle centre C, basis (u, v) and radius r of (3.5)-(3.12), in the left arm's frame"""
        h_vec = (np.asarray(hand, dtype=float).reshape(3) - self.shoulder) * self._flip
        h = float(np.linalg.norm(h_vec))
        l1, l2 = self.upper_arm, self.forearm
        if not abs(l1 - l2) <= h <= l1 + l2:
            raise InvalidInput(
                f"hand_position is {h:.4f} m from the shoulder; reachable distances are "
                f"[{abs(l1 - l2):.4f}, {l1 + l2:.4f}] m",
                field="hand_position",
            )
        cos_elbow = np.clip((h * h - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
        theta4 = -np.arccos(cos_elbow)  # (3.5), negative flexes
        beta = np.arctan2(l2 * np.sin(-theta4), l1 + l2 * cos_elbow)  # (3.6), angle at the shoulder
        n = h_vec / h
        centre = np.cos(beta) * l1 * n  # (3.7)
        radius = np.sin(beta) * l1  # (3.8)
        a = np.array([0.0, 0.0, -1.0])  # vertical, pointing down: alpha^e = 0 puts the elbow lowest
        u = a - a.dot(n) * n  # (3.10)
        norm_u = np.linalg.norm(u)
        if norm_u < 1e-9:
            raise InvalidInput(
                "hand_position is vertically aligned with the shoulder (singular)", field="alpha"
            )
        u /= norm_u
        v = np.cross(n, u)  # (3.11)
        return np.array([theta4]), centre, np.stack([u, v]), radius, h

    def inverse(self, hand: ArrayLike, alpha: float) -> np.ndarray:
        """Joint angles (4,) putting the hand point at `hand` with the arm plane at alpha^e (3.5)-(3.17).

        alpha^e [rad] is the angle between the plane (shoulder, elbow, hand) and the vertical plane through
        the shoulder and the hand; 0 puts the elbow at its lowest. The right arm's alpha^e is the mirrored
        left one's. Angles are not clipped to the joint limits (see :meth:`posture_for`).
        """
        theta4, centre, (u, v), radius, _ = self._circle(np.asarray(hand, dtype=float))
        elbow = centre + radius * (np.cos(alpha) * u + np.sin(alpha) * v)  # (3.13)
        d1 = elbow / self.upper_arm
        # (3.15)-(3.16) in this file's conventions: d1 = R_y(q1) R_z(q2) e_x.
        q2 = np.arcsin(np.clip(d1[1], -1.0, 1.0))
        q1 = np.arctan2(-d1[2], d1[0])
        # (3.17): forearm direction in the frame after pitch and roll is R_x(q3) R_y(q4) e_x.
        f_world = ((np.asarray(hand, dtype=float) - self.shoulder) * self._flip - elbow) / self.forearm
        f = _rot_z(np.cos(q2), -np.sin(q2), _rot_y(np.cos(q1), -np.sin(q1), f_world))
        q3 = np.arctan2(-f[1], f[2]) if np.sin(-theta4[0]) > 1e-12 else 0.0
        q = np.array([q1, q2, q3, theta4[0]])
        return q * (self.mirror_sign if self.side == "right" else 1.0)

    def elbow_angle(self, q: np.ndarray) -> float:
        """alpha^e [rad] of the posture q (4,): the inverse of :meth:`inverse` for the elbow's position."""
        hand = self.hand_position(q)
        _, centre, (u, v), _, _ = self._circle(hand)
        e = (self.elbow_position(q) - self.shoulder) * self._flip - centre
        return float(np.arctan2(e.dot(v), e.dot(u)))

    def posture_for(self, hand: ArrayLike, n_alpha: int = 72) -> np.ndarray:
        """Posture (4,) reaching `hand` with the alpha^e (of n_alpha) nearest the rest posture in limits.

        Postures outside the joint limits are clipped when no alpha^e keeps them inside.
        """
        alphas = np.linspace(-np.pi, np.pi, n_alpha, endpoint=False)
        postures = np.array([self.inverse(hand, a) for a in alphas])
        outside = np.maximum(self.lower - postures, 0) + np.maximum(postures - self.upper, 0)
        span = self.upper - self.lower
        score = outside.sum(axis=1) * 1e3 + np.sum(((postures - self.rest) / span) ** 2, axis=1)
        return np.clip(postures[np.argmin(score)], self.lower, self.upper)
