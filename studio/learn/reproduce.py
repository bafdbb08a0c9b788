"""How to imitate: reproduce a learned task with a robot's arms in a new situation (3.4.3-3.4.5).

For each arm given, the generalised frames are rescaled to the robot's workspace and mirrored for the arm
opposite to the demonstrating one (y -> -y, joints times the arm's ``mirror_sign``), the object frames are
moved to the new object positions, a reproduction is computed by the gamma balance (3.33) with the search of
(3.34)-(3.40) or by the constraint-based IK (3.47), and the arm with the lower cost H (3.29) is kept (the
sugar task, 3.4.5).
"""

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput
from studio.learn.cost import frame_alphas, frame_cost, precision, total_cost
from studio.learn.gamma import GammaSearch, search_gamma
from studio.learn.ik import (
    OURS_IK,
    GammaIK,
    constraint_ik,
    constraint_step,
    forward_many,
    gamma_rollout,
    latent_frame,
)
from studio.learn.kinematics import HOAP_MIRROR_SIGN, Kinematics
from studio.learn.task_model import DemoArrays, TaskModel, fit_task_model

__all__ = ["DemoArrays", "Reproduction", "TaskModel", "fit_task_model", "reproduce"]

_METHODS = ("gamma-ik", "constraint-ik")
_MIRROR_XYZ = np.array([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class Reproduction:
    """The chosen arm's reproduction.

    Attributes
    ----------
    arm : key of the chosen arm
    t : (T,) [s]
    joint_angles : (T, n) [rad], within the arm's joint limits, each step within velocity_limit * dt
    hand_path : (T, 3) [m]
    gripper : (T,) hand command in {0, 1}
    H : total cost (3.29) in [0, 1]
    H_per_frame : frame -> H_f (3.26), before the alphas
    gamma : gamma* for "gamma-ik", else None
    per_arm_H : arm -> total H of that arm's best reproduction
    search : the gamma search of the chosen arm ("gamma-ik"), else None
    """

    arm: str
    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    gripper: np.ndarray
    H: float
    H_per_frame: dict[str, float]
    gamma: float | None
    per_arm_H: dict[str, float]
    search: GammaSearch | None


@dataclass(frozen=True)
class _Targets:
    """One arm's view of the task: per frame target (T, d), weight matrices, w_i, e_max and object paths."""

    mean: dict[str, np.ndarray]
    weight: dict[str, np.ndarray]
    w: dict[str, np.ndarray]
    error_max: dict[str, np.ndarray]
    alphas: dict[str, float]
    object_path: dict[str, np.ndarray]
    joint_basis: np.ndarray | None


def _arm_targets(
    model: TaskModel,
    kin: Kinematics,
    mirror: bool,
    objects: Mapping[str, ArrayLike],
    object_velocity: Mapping[str, ArrayLike],
    scale: float,
    origin: np.ndarray,
    shrinkage: float,
) -> _Targets:
    n = np.asarray(kin.lower).size
    sign = np.asarray(getattr(kin, "mirror_sign", HOAP_MIRROR_SIGN if n == 4 else np.ones(n)), float)
    mean, weight, w, error_max, paths, present = {}, {}, {}, {}, {}, {}
    for name, result in model.generalized.items():
        mu, cov = result.mean, result.covariance
        if name == "joints":
            present[name] = mu.shape[1] == n
            s, factor = (sign if mirror else np.ones(mu.shape[1])), 1.0
        else:
            s, factor = (_MIRROR_XYZ if mirror else np.ones(3)), scale
            present[name] = True
            if name == "hand":
                mu = origin + factor * (mu - origin)
            else:
                obj = name.removeprefix("object:")
                present[name] = obj in objects
                if present[name]:
                    o = np.asarray(objects[obj], float).reshape(3)
                    v = np.asarray(object_velocity.get(obj, np.zeros(3)), float).reshape(3)
                    paths[name] = o + np.outer(model.t - model.t[0], v)
                mu = factor * mu
        if not present[name]:
            continue
        mean[name] = mu * s
        if name in model.spaces:  # W = A W_zeta A^T, nothing asked outside the latent space (3.51)
            space, latent = model.spaces[name], model.latent_generalized[name]
            w0 = latent_frame(space.components_, space.mean_, latent.mean, latent.covariance, shrinkage)[1]
        else:
            w0 = precision(cov, shrinkage)
        weight[name] = w0 * s[:, None] * s[None, :] / factor**2  # W of the rescaled, mirrored frame
        w[name] = model.variable_weights[name]
        error_max[name] = factor * np.maximum(model.scales[name], 0.05 * model.scales[name].max() + 1e-9)
    alphas = frame_alphas(model.alphas, present)
    basis = None
    if "joints" in mean and "joints" in model.spaces:
        a_theta = model.spaces["joints"].components_  # A_theta of (3.48), mirrored with the joints
        basis = (sign if mirror else np.ones(n))[:, None] * a_theta
    return _Targets(mean, weight, w, error_max, {k: a for k, a in alphas.items() if k in mean}, paths, basis)


def _costs(kin: Kinematics, tg: _Targets, q: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Total H (B,) and H_f per frame (B,) of joint trajectories q (B, T, n) (3.29)."""
    batch, steps, n = q.shape
    x = forward_many(kin, q.reshape(-1, n))[0].reshape(batch, steps, 3)
    per_frame = {}
    for name, target in tg.mean.items():
        if name == "joints":
            xi = q
        elif name == "hand":
            xi = x
        else:
            xi = x - tg.object_path[name]
        per_frame[name] = frame_cost(xi, target, tg.w[name], tg.error_max[name])
    return total_cost(per_frame, tg.alphas), per_frame


def _hand_path(kin: Kinematics, tg: _Targets) -> np.ndarray:
    """Hand path (T, 3) fusing the hand and object frames by their weighted precisions (Gaussian product)."""
    cart = [f for f in tg.mean if f != "joints"]
    if not cart:
        return forward_many(kin, tg.mean["joints"])[0]
    targets = {f: tg.mean[f] + tg.object_path.get(f, 0.0) for f in cart}  # hand positions asked (T, 3)
    m = sum(tg.alphas[f] * tg.weight[f] for f in cart)
    rhs = sum(np.einsum("tij,tj->ti", tg.alphas[f] * tg.weight[f], targets[f]) for f in cart)
    # A light pull to the mean target keeps directions no frame weighs (latent spaces) where they were.
    ridge = 1e-6 * np.trace(m, axis1=1, axis2=2)[:, None] / 3 + 1e-12
    rhs = rhs + ridge * np.mean([targets[f] for f in cart], axis=0)
    return np.linalg.solve(m + ridge[..., None] * np.eye(3), rhs[..., None])[..., 0]


def _weighted(tg: _Targets, n: int, steps: int) -> dict[str, np.ndarray]:
    """alpha_f W_f per frame, with a vanishing joint weight when the joint frame is missing."""
    out = {f: tg.alphas[f] * tg.weight[f] for f in tg.mean}
    out.setdefault("joints", np.zeros((steps, n, n)))
    out.setdefault("hand", np.zeros((steps, 3, 3)))
    return out


def _start_posture(
    kin: Kinematics, tg: _Targets, weights: dict[str, np.ndarray], joint: np.ndarray
) -> np.ndarray:
    """The weighted compromise between the frames at t = 0, by iterating (3.47) in place from theta(0)."""
    q = np.clip(joint[0], kin.lower, kin.upper)
    objs = [f for f in tg.mean if f.startswith("object:")]
    w_y = np.array([weights[f][0] for f in objs]).reshape(-1, 3, 3)
    hand = tg.mean.get("hand", np.zeros((1, 3)))[0]
    for _ in range(30):
        x, jac = kin.forward(q)
        c4 = np.array([tg.mean[f][0] + tg.object_path[f][0] - x for f in objs]).reshape(-1, 3)
        step = constraint_step(jac, weights["joints"][0], joint[0] - q, weights["hand"][0], hand - x, w_y, c4)
        q = np.clip(q + step, kin.lower, kin.upper)
    return q


def _reproduce_arm(
    model: TaskModel,
    kin: Kinematics,
    side: str,
    start: ArrayLike | None,
    tg: _Targets,
    method: str,
    ik: GammaIK,
) -> Reproduction:
    n, steps = np.asarray(kin.lower).size, model.t.size
    weights = _weighted(tg, n, steps)
    joint = tg.mean.get("joints", np.repeat(np.asarray(kin.rest, float)[None], steps, axis=0))
    q0 = _start_posture(kin, tg, weights, joint) if start is None else np.asarray(start, float)
    bound = np.asarray(kin.velocity_limit, float) * (model.t[1] - model.t[0])  # [rad] per step
    search = None
    if method == "gamma-ik":
        hand = _hand_path(kin, tg)

        def rollout(gamma: np.ndarray | float) -> np.ndarray:
            return gamma_rollout(
                kin, q0, hand, joint, gamma, max_step=bound, feedback=ik.feedback, null_gain=ik.null_gain
            )

        search = search_gamma(lambda g: _costs(kin, tg, rollout(g))[0])
        q = rollout(search.gamma)
    else:
        objs = [f for f in tg.mean if f.startswith("object:")]
        q = constraint_ik(
            kin,
            q0,
            joint,
            weights["joints"],
            tg.mean.get("hand", np.zeros((steps, 3))),
            weights["hand"],
            object_target=np.array([tg.mean[f] for f in objs]) if objs else None,
            w_y=np.array([weights[f] for f in objs]) if objs else None,
            object_path=np.array([tg.object_path[f] for f in objs]) if objs else None,
            basis=tg.joint_basis,
            max_step=bound,
        )
    total, per_frame = _costs(kin, tg, q[None])
    return Reproduction(
        arm=side,
        t=model.t.copy(),
        joint_angles=q,
        hand_path=forward_many(kin, q)[0],
        gripper=model.gripper(),
        H=float(total[0]),
        H_per_frame={f: float(h[0]) for f, h in per_frame.items()},
        gamma=None if search is None else search.gamma,
        per_arm_H={},
        search=search,
    )


def reproduce(
    model: TaskModel,
    arms: Mapping[str, Kinematics],
    start: Mapping[str, ArrayLike] | None = None,
    objects: Mapping[str, ArrayLike] | None = None,
    method: Literal["gamma-ik", "constraint-ik"] = "gamma-ik",
    object_velocity: Mapping[str, ArrayLike] | None = None,
    *,
    scale: float = 1.0,
    scale_origin: ArrayLike | None = None,
    shrinkage: float = 0.05,
    ik: GammaIK = OURS_IK,
) -> Reproduction:
    """Best reproduction of the task over the arms given, by the lower H (3.29).

    Parameters
    ----------
    model : TaskModel
    arms : side ("left"/"right" or any name) -> Kinematics
        An arm on the other side than the model's demonstrating arm gets the mirrored task.
    start : side -> (n,) start posture [rad], optional
        Default: the weighted compromise between the frames at t = 0, starting from the generalised joints.
    objects : object name -> (3,) position [m] at t = 0; an object frame without a position is weighted 0.
    method : "gamma-ik" (3.33)-(3.40) or "constraint-ik" (3.47); with a model fitted with ``latent=True`` the
        constraint-based IK runs in the PCA latent spaces (3.51)-(3.53).
    object_velocity : object name -> (3,) o. [m/s] during the reproduction (3.47), default still.
    scale, scale_origin : rescaling of the hand and object frames to the robot's workspace (3.4.3): x ->
        origin + scale (x - origin), y -> scale y (see :mod:`studio.learn.correspondence`), before mirroring.
    shrinkage : float
        W = (Sigma + shrinkage * mean variance * I)^-1 (3.42, regularised): with a few demonstrations the GMR
        covariance is nearly singular across them, and an unshrunk inverse makes every frame look rigid.
    ik : GammaIK
        The gamma-balance IK's settings: :data:`~studio.learn.ik.OURS_IK` (the studio's) or
        :data:`~studio.learn.ik.THESIS_IK` ((3.30) open loop).
    """
    if method not in _METHODS:
        raise InvalidInput(f"method must be one of {_METHODS}, got {method!r}", field="method")
    if not arms:
        raise InvalidInput("arms must name at least one arm", field="arms")
    if not np.isfinite(scale) or scale <= 0:
        raise InvalidInput(f"scale must be positive, got {scale}", field="scale")
    if not 0 <= shrinkage < 1:
        raise InvalidInput(f"shrinkage must be in [0, 1), got {shrinkage}", field="shrinkage")
    objects, velocity, start = dict(objects or {}), dict(object_velocity or {}), dict(start or {})
    for name, o in [*objects.items(), *velocity.items()]:
        if np.asarray(o, float).shape != (3,) or not np.all(np.isfinite(np.asarray(o, float))):
            raise InvalidInput(
                f"objects[{name!r}] must be a finite (3,) position or velocity", field="objects"
            )
    origin = np.zeros(3) if scale_origin is None else np.asarray(scale_origin, float).reshape(3)
    results = {}
    for side, kin in arms.items():
        mirror = model.arm in ("left", "right") and side in ("left", "right") and side != model.arm
        tg = _arm_targets(model, kin, mirror, objects, velocity, scale, origin, shrinkage)
        results[side] = _reproduce_arm(model, kin, side, start.get(side), tg, method, ik)
    per_arm = {side: r.H for side, r in results.items()}
    best = results[min(per_arm, key=per_arm.get)]
    return replace(best, per_arm_H=per_arm)
