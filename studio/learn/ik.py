"""Inverse kinematics along a trajectory: pseudo-inverse with null-space pull (3.30)-(3.32), the gamma balance
with the demonstrated joint trajectory (3.33) and the constraint-based IK (3.43)-(3.47) with its PCA form
(3.51).

Every function integrates step by step from a start posture and clips the posture to the joint limits at every
step. The Cartesian velocity asked at step k is the target at k minus where the hand is after step k - 1 (as
c_2 of 3.4.4 is); :func:`gamma_rollout` mixes that feedback with the open-loop x. of (3.30) (``feedback``).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput
from studio.learn.cost import precision
from studio.learn.kinematics import Kinematics

_RIDGE = 1e-9  # relative damping keeping every solve finite at singular postures


@dataclass(frozen=True)
class GammaIK:
    """Settings of the gamma-balance IK (3.30)-(3.33) that the thesis leaves open or that we changed.

    Attributes
    ----------
    feedback : float in [0, 1]
        Share of the hand's error fed back into the hand velocity asked (0: the open-loop x. of 3.30).
    null_gain : float
        alpha of (3.30): the pull toward the rest posture in the null space of J, per step.
    """

    feedback: float
    null_gain: float


THESIS_IK = GammaIK(feedback=0.0, null_gain=0.0)
"""(3.30) as written: the open-loop x. of the hand path; alpha, which the thesis does not give, 0."""
OURS_IK = GammaIK(feedback=0.2, null_gain=0.1)
"""Ours: 20 % of the hand's error fed back (the hand drifts less from the path) and a rest-posture pull of
0.1 per step (keeps the elbow away from the joint limits); they make a hump in H(gamma) and push the
stirring minima of fig. 3.9 to the ends."""


def forward_many(kin: Kinematics, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hand positions (B, 3) and Jacobians (B, 3, n) of postures q (B, n), by ``kin.forward_batch`` if any."""
    batch = getattr(kin, "forward_batch", None)
    if batch is not None and q.shape[0] > 4:
        return batch(q)
    out = [kin.forward(row) for row in q]
    return np.array([p for p, _ in out]), np.array([j for _, j in out])


def _check_start(kin: Kinematics, start: ArrayLike) -> np.ndarray:
    q = np.asarray(start, dtype=float)
    n = np.asarray(kin.lower).size
    if q.shape != (n,) or not np.all(np.isfinite(q)):
        raise InvalidInput(f"start must be {n} finite joint angles [rad], got shape {q.shape}", field="start")
    return np.clip(q, kin.lower, kin.upper)


def _solve_sym(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve a x = b for stacked symmetric positive semi-definite a (..., d, d), with a small ridge."""
    d = a.shape[-1]
    level = np.trace(a, axis1=-2, axis2=-1)[..., None, None] / d
    return np.linalg.solve(a + (_RIDGE * level + 1e-15) * np.eye(d), b[..., None])[..., 0]


def gamma_rollout(
    kin: Kinematics,
    start: ArrayLike,
    hand_path: ArrayLike,
    joint_path: ArrayLike,
    gammas: ArrayLike,
    *,
    null_gain: float = 0.1,
    feedback: float = 0.2,
    max_step: ArrayLike = 0.2,
) -> np.ndarray:
    """Joint trajectories balancing the hand path's IK and the demonstrated joint motion (3.30)-(3.33).

    theta._k = gamma theta.^c_k + (1 - gamma) theta.^j_k, with theta.^c the pseudo-inverse solution
    (3.30)-(3.31) for the hand path plus a pull toward the rest posture in the null space of J (gradient of
    3.32), and theta.^j the demonstrated joint velocity.

    Parameters
    ----------
    kin : Kinematics
    start : (n,) start posture [rad]
    hand_path : (T, 3) hand positions to follow [m]
    joint_path : (T, n) demonstrated (generalised) joint angles [rad]
    gammas : (B,) or scalar
        gamma in [0, 1]: 1 follows the hand path, 0 the joint motion.
    null_gain : float
        alpha of (3.30), per step.
    feedback : float in [0, 1]
        The hand velocity asked is x^d_k - x^d_k-1 + feedback (x^d_k-1 - x_k-1): 0 is the thesis's open-loop
        x. of the hand path, 1 asks for the target itself at every step (full closed loop).
    max_step : float or (n,)
        Bound on each joint's step [rad] (e.g. the velocity limit times the time step); it also tames J+ near
        a singularity (the arm stretched).

    Returns
    -------
    ndarray of shape (B, T, n), or (T, n) for a scalar gamma
    """
    q0 = _check_start(kin, start)
    x_target, q_demo = np.asarray(hand_path, float), np.asarray(joint_path, float)
    g = np.asarray(gammas, dtype=float)
    gam = np.clip(np.atleast_1d(g), 0.0, 1.0)[:, None]  # (B, 1)
    n, steps = q0.size, x_target.shape[0]
    q_dot_j = np.diff(q_demo, axis=0)  # (T-1, n)
    out = np.empty((gam.shape[0], steps, n))
    q = np.repeat(q0[None], gam.shape[0], axis=0)
    out[:, 0] = q
    x_step = np.diff(x_target, axis=0)  # (T-1, 3)
    joint_step = (1.0 - gam)[:, :, None] * q_dot_j[None]  # (B, T-1, n)
    lower, upper, rest = np.asarray(kin.lower), np.asarray(kin.upper), np.asarray(kin.rest)
    ridge = 1e-12 * np.eye(3)
    bound = np.asarray(max_step, float)
    for k in range(1, steps):
        x, jac = forward_many(kin, q)  # (B, 3), (B, 3, n)
        jac_t = np.swapaxes(jac, 1, 2)
        pull = null_gain * (rest - q)  # -d/dtheta of (3.32), squared form
        # J+ x. + (I - J+ J) pull = pull + J^T (J J^T)^-1 (x. - J pull)   (3.30)-(3.31)
        x_dot = x_step[k - 1] + feedback * (x_target[k - 1] - x) - (jac @ pull[..., None])[..., 0]
        q_dot_c = (jac_t @ np.linalg.solve(jac @ jac_t + ridge, x_dot[..., None]))[..., 0] + pull
        step = np.clip(gam * q_dot_c + joint_step[:, k - 1], -bound, bound)  # (3.33)
        q = np.clip(q + step, lower, upper)
        out[:, k] = q
    return out if g.ndim else out[0]


def pseudo_inverse_ik(
    kin: Kinematics, start: ArrayLike, hand_path: ArrayLike, *, null_gain: float = 0.1
) -> np.ndarray:
    """Joint trajectory (T, n) following the hand path by (3.30)-(3.32), closed loop (gamma = 1)."""
    path = np.asarray(hand_path, float)
    joints = np.zeros((path.shape[0], np.asarray(start).size))
    return gamma_rollout(kin, start, path, joints, 1.0, null_gain=null_gain, feedback=1.0)


def constraint_step(
    jacobian: np.ndarray,
    w_theta: np.ndarray,
    c1: np.ndarray,
    w_x: np.ndarray,
    c2: np.ndarray,
    w_y: np.ndarray | None = None,
    c4: np.ndarray | None = None,
) -> np.ndarray:
    """One joint velocity of the constraint-based IK (3.47), for G objects.

    theta.^r = (W^theta + J^T W^x J + sum_i J^T W^y_i J)^-1 (W^theta c_1 + J^T W^x c_2 + sum_i J^T W^y_i
    c_4i).

    Parameters
    ----------
    jacobian : (3, n)
    w_theta : (n, n); c1 : (n,)
        Joint weight and joint step asked (target angles minus current).
    w_x : (3, 3); c2 : (3,)
        Hand weight and hand step asked.
    w_y : (G, 3, 3), optional; c4 : (G, 3), optional
        Hand-object weights and steps asked (c_4 = c_3 + o., errata of 3.47).
    """
    m, b = w_x, w_x @ c2
    if w_y is not None and len(w_y):
        m = m + w_y.sum(axis=0)
        b = b + np.einsum("gij,gj->i", w_y, c4)
    a = w_theta + jacobian.T @ m @ jacobian
    return _solve_sym(a, w_theta @ c1 + jacobian.T @ b)


def constraint_ik(
    kin: Kinematics,
    start: ArrayLike,
    joint_target: ArrayLike,
    w_theta: ArrayLike,
    hand_target: ArrayLike,
    w_x: ArrayLike,
    *,
    object_target: ArrayLike | None = None,
    w_y: ArrayLike | None = None,
    object_path: ArrayLike | None = None,
    basis: ArrayLike | None = None,
    max_step: ArrayLike = np.inf,
) -> np.ndarray:
    """Joint trajectory (T, n) of the constraint-based IK (3.47), theta_k = theta_k-1 + theta._k from `start`.

    Parameters
    ----------
    kin : Kinematics
    start : (n,)
    joint_target : (T, n); w_theta : (T, n, n)
        Generalised joint angles theta and W^theta (3.42).
    hand_target : (T, 3); w_x : (T, 3, 3)
        Generalised hand path x and W^x.
    object_target : (G, T, 3), optional; w_y : (G, T, 3, 3), optional
        Generalised hand-object vectors y_i = x - o_i and W^y_i.
    object_path : (G, T, 3), optional
        Object positions o_i over the reproduction. The object term asks the hand to move by
        c_4 = y_k - (x_k-1 - o_k-1) + o._k dt = y_k + o_k - x_k-1 (errata of 3.47).
    basis : (n, D), optional
        Orthonormal joint basis A_theta (3.48): the joint velocity is A_theta zeta. (the PCA form, 3.51).
    max_step : float or (n,)
        Bound on each joint's step [rad], e.g. the velocity limit times the time step; default none.
    """
    q = _check_start(kin, start)
    th, wt = np.asarray(joint_target, float), np.asarray(w_theta, float)
    x_d, wx = np.asarray(hand_target, float), np.asarray(w_x, float)
    m = wx.copy()  # (T, 3, 3): W^x + sum_i W^y_i
    p = np.einsum("tij,tj->ti", wx, x_d)  # (T, 3): W^x x + sum_i W^y_i (y_i + o_i)
    if object_target is not None:
        wy = np.asarray(w_y, float)
        m += wy.sum(axis=0)
        p += np.einsum("gtij,gtj->ti", wy, np.asarray(object_target, float) + np.asarray(object_path, float))
    wt_th = np.einsum("tij,tj->ti", wt, th)
    a_basis = None if basis is None else np.asarray(basis, float)
    bound = np.asarray(max_step, float)
    out = np.empty_like(th)
    out[0] = q
    eye = np.eye(q.size if a_basis is None else a_basis.shape[1])
    for k in range(1, th.shape[0]):
        x, jac = kin.forward(q)
        jm = jac.T @ m[k]
        a = wt[k] + jm @ jac
        b = wt_th[k] - wt[k] @ q + jac.T @ p[k] - jm @ x
        if a_basis is not None:
            a, b = a_basis.T @ a @ a_basis, a_basis.T @ b
        level = np.trace(a) / eye.shape[0]
        step = np.linalg.solve(a + (_RIDGE * level + 1e-15) * eye, b)
        step = step if a_basis is None else a_basis @ step
        q = np.clip(q + np.clip(step, -bound, bound), kin.lower, kin.upper)
        out[k] = q
    return out


def latent_frame(
    components: ArrayLike,
    mean: ArrayLike,
    latent_mean: ArrayLike,
    latent_covariance: ArrayLike,
    reg: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Target (T, d) and weight (T, d, d) in data space of a frame encoded by PCA (3.48)-(3.53).

    With xi = A zeta + mean (A orthonormal, (d, D)), the latent cost (zeta. - C)^T W_zeta (zeta. - C) equals
    the data-space one with W = A W_zeta A^T and target A zeta^ + mean; this is how (3.51) enters
    :func:`constraint_ik` (A^z = (A^y)^-1 A^x of 3.53 becomes A^y^T A^x).
    """
    a = np.asarray(components, float)
    w_latent = precision(latent_covariance, reg)  # (T, D, D)
    target = np.asarray(latent_mean, float) @ a.T + np.asarray(mean, float)
    return target, np.einsum("iD,tDE,jE->tij", a, w_latent, a)
