"""What to imitate: one GMM per frame of reference over the demonstrations and the weights they imply (3.4.2).

Frames are "joints" (theta, (T, n)), "hand" (x, (T, 3)) and "object:<name>" (y = x - o, (T, 3)); the binary
hand command h (table 3.1) has its own GMM on [t, h]. Demonstrations are resampled to a common time base
first.
"""

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from studio.exceptions import DemonstrationError, InvalidInput
from studio.learn.cost import frame_alphas, relevance, variable_weights
from studio.learn.gmm import GMM
from studio.learn.gmr import GMRResult, gmr
from studio.learn.latent import LatentSpace

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class DemoArrays:
    """One demonstration as arrays; :class:`studio.demos.demonstration.Demonstration` has the same attributes
    (duck typing).

    Attributes
    ----------
    t : (T,) [s], increasing
    joint_angles : (T, n) [rad]
    hand_path : (T, 3) [m]
    objects : mapping name -> (T, 3) [m]
    gripper : (T,) binary hand command h (1 = closed)
    arm : "left", "right" or None (unknown)
    """

    t: np.ndarray
    joint_angles: np.ndarray
    hand_path: np.ndarray
    objects: Mapping[str, np.ndarray] = field(default_factory=dict)
    gripper: np.ndarray | None = None
    arm: str | None = None


def _resample(t: np.ndarray, x: np.ndarray, n_samples: int) -> np.ndarray:
    s = (t - t[0]) / (t[-1] - t[0])
    grid = np.linspace(0.0, 1.0, n_samples)
    x = x.reshape(len(t), -1)
    return np.column_stack([np.interp(grid, s, x[:, j]) for j in range(x.shape[1])])


def _frame_data(demo: Any, name: str) -> np.ndarray:
    if name == "joints":
        return np.asarray(demo.joint_angles, float)
    if name == "hand":
        return np.asarray(demo.hand_path, float)
    obj = name.removeprefix("object:")
    if not name.startswith("object:") or obj not in demo.objects:
        raise InvalidInput(
            f"frame {name!r} is not 'joints', 'hand' or 'object:<name>' with <name> among "
            f"{sorted(demo.objects)}",
            field="frames",
        )
    return np.asarray(demo.hand_path, float) - np.asarray(demo.objects[obj], float)


@dataclass(frozen=True)
class TaskModel:
    """The learned task: per-frame GMMs on [t, xi], their spreads, the alphas and the hand command.

    Attributes
    ----------
    t : (T,) common time base [s]
    frames : names of the encoded frames
    gmms : frame -> GMM on [t, xi]
    scales : frame -> (d,) standard deviation of each variable over all demonstrations (v_max of 3.28)
    alphas : frame -> alpha (3.29); the object frames share alpha_3 equally
    gripper_gmm : GMM on [t, h], or None when no demonstration has a hand command
    arm : the demonstrating arm ("left"/"right"), or None
    n_demonstrations : int
    spaces : frame -> PCA latent space (3.48)-(3.50) whose coordinates the frame's GMM encodes (when fitted
        with ``latent=True``; empty otherwise)
    """

    t: np.ndarray
    frames: tuple[str, ...]
    gmms: Mapping[str, GMM]
    scales: Mapping[str, np.ndarray]
    alphas: Mapping[str, float]
    gripper_gmm: GMM | None
    arm: str | None
    n_demonstrations: int
    spaces: Mapping[str, LatentSpace] = field(default_factory=dict)

    @functools.cached_property
    def latent_generalized(self) -> dict[str, GMRResult]:
        """GMR (3.22)-(3.24) of every frame at the time base, in the GMM's own (latent or data) space."""
        return {name: gmr(gmm, self.t, [0], range(1, gmm.means_.shape[1])) for name, gmm in self.gmms.items()}

    @functools.cached_property
    def generalized(self) -> dict[str, GMRResult]:
        """GMR of every frame in data space: mean (T, d), covariance (T, d, d) (A Sigma A^T if latent)."""
        out = dict(self.latent_generalized)
        for name, space in self.spaces.items():
            r, a = out[name], space.components_
            cov = np.einsum("iD,tDE,jE->tij", a, r.covariance, a)
            out[name] = GMRResult(space.reconstruct(r.mean), cov, r.responsibilities)
        return out

    @functools.cached_property
    def variable_weights(self) -> dict[str, np.ndarray]:
        """w_i (3.27) of each variable of each frame, in [0, 1]: what mattered across the demonstrations."""
        return {
            name: variable_weights(np.diagonal(r.covariance, axis1=1, axis2=2), self.scales[name])
            for name, r in self.generalized.items()
        }

    @property
    def frame_weights(self) -> dict[str, float]:
        """Mean w_i of each frame, in [0, 1]."""
        return {name: float(np.mean(w)) for name, w in self.variable_weights.items()}

    @functools.cached_property
    def relevance(self) -> dict[str, np.ndarray]:
        """Per frame, (T,) how constrained it is along the motion (1 = identical in every demonstration)."""
        return {
            name: relevance(np.diagonal(r.covariance, axis1=1, axis2=2), self.scales[name])
            for name, r in self.generalized.items()
        }

    def gripper(self) -> np.ndarray:
        """Reproduced hand command (T,) in {0, 1}: GMR of h thresholded at 0.5 (zeros without a model)."""
        if self.gripper_gmm is None:
            return np.zeros_like(self.t)
        return (gmr(self.gripper_gmm, self.t, [0], [1]).mean[:, 0] >= 0.5).astype(float)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe description (schema_version 1)."""
        return {
            "schema_version": SCHEMA_VERSION,
            "t": self.t.tolist(),
            "frames": list(self.frames),
            "gmms": {name: g.to_dict() for name, g in self.gmms.items()},
            "scales": {name: np.asarray(s).tolist() for name, s in self.scales.items()},
            "alphas": dict(self.alphas),
            "gripper_gmm": None if self.gripper_gmm is None else self.gripper_gmm.to_dict(),
            "arm": self.arm,
            "n_demonstrations": self.n_demonstrations,
            "spaces": {name: space.to_dict() for name, space in self.spaces.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "TaskModel":
        """Inverse of :meth:`to_dict`."""
        if data.get("schema_version") != SCHEMA_VERSION:
            raise InvalidInput(
                f"schema_version must be {SCHEMA_VERSION}, got {data.get('schema_version')!r}",
                field="schema_version",
            )
        grip = data["gripper_gmm"]
        return cls(
            t=np.asarray(data["t"], float),
            frames=tuple(data["frames"]),
            gmms={name: GMM.from_dict(g) for name, g in data["gmms"].items()},
            scales={name: np.asarray(s, float) for name, s in data["scales"].items()},
            alphas={name: float(a) for name, a in data["alphas"].items()},
            gripper_gmm=None if grip is None else GMM.from_dict(grip),
            arm=data["arm"],
            n_demonstrations=int(data["n_demonstrations"]),
            spaces={name: LatentSpace.from_dict(sp) for name, sp in data.get("spaces", {}).items()},
        )


def _check_demo(i: int, demo: Any) -> None:
    t = np.asarray(demo.t, float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
        raise DemonstrationError(f"demos[{i}].t must be >= 2 strictly increasing times [s]", field="t")
    arrays = {"joint_angles": demo.joint_angles, "hand_path": demo.hand_path, **dict(demo.objects)}
    for name, a in arrays.items():
        a = np.asarray(a, float)
        if a.shape[0] != t.size or not np.all(np.isfinite(a)):
            raise DemonstrationError(
                f"demos[{i}].{name} must have {t.size} finite rows, got shape {a.shape}", field=name
            )


def fit_task_model(
    demos: Sequence[Any],
    frames: Sequence[str] | None = None,
    n_components: int | Literal["auto"] = "auto",
    alphas: Sequence[float] | Mapping[str, float] = (1 / 3, 1 / 3, 1 / 3),
    seed: int = 0,
    *,
    n_samples: int = 100,
    latent: bool = False,
) -> TaskModel:
    """Encode demonstrations per frame of reference (3.18)-(3.21).

    Parameters
    ----------
    demos : sequence of DemoArrays-like
        At least 1 (with one, every variance is the GMM's regularisation).
    frames : names, default ("joints", "hand", "object:<name>" for every object of the first demonstration)
    n_components : K of every GMM, or "auto" (BIC).
    alphas : (alpha_1, alpha_2, alpha_3) for joints, hand, objects (3.29), or a mapping frame -> alpha.
    seed : seeds the EM initialisations.
    n_samples : T of the common time base.
    latent : encode each frame in its PCA latent space (3.48)-(3.50), dimension chosen automatically.
    """
    if len(demos) == 0:
        raise DemonstrationError("demos must hold at least 1 demonstration", field="demos")
    if n_samples < 2:
        raise InvalidInput(f"n_samples must be >= 2, got {n_samples}", field="n_samples")
    for i, demo in enumerate(demos):
        _check_demo(i, demo)
    names = (
        tuple(frames)
        if frames is not None
        else ("joints", "hand", *(f"object:{o}" for o in demos[0].objects))
    )
    objects = [f for f in names if f.startswith("object:")]
    if isinstance(alphas, Mapping):
        alpha = dict(alphas)
    else:
        a1, a2, a3 = (float(a) for a in alphas)
        alpha = {"joints": a1, "hand": a2, **{f: a3 / len(objects) for f in objects}}
        if not objects:
            alpha["object"] = a3  # No object frame: alpha_3 is missing and the others are rescaled.
    alpha = frame_alphas(alpha, {f: True for f in names})
    alpha = {f: a for f, a in alpha.items() if f in names}
    duration = float(np.mean([np.asarray(d.t, float)[-1] - np.asarray(d.t, float)[0] for d in demos]))
    t = np.linspace(0.0, duration, n_samples)
    gmms, scales, spaces = {}, {}, {}
    for name in names:
        data = [_resample(np.asarray(d.t, float), _frame_data(d, name), n_samples) for d in demos]
        scales[name] = np.concatenate(data).std(axis=0)
        if latent:
            spaces[name] = LatentSpace().fit(np.concatenate(data))
            data = [spaces[name].project(x) for x in data]
        gmms[name] = GMM(n_components, random_state=seed).fit_demonstrations(t, data)
    grips = [d.gripper for d in demos if getattr(d, "gripper", None) is not None]
    gripper_gmm = None
    if len(grips) == len(demos):
        data = [
            _resample(np.asarray(d.t, float), np.asarray(g, float), n_samples)
            for d, g in zip(demos, grips, strict=True)
        ]
        gripper_gmm = GMM(n_components, random_state=seed).fit_demonstrations(t, data)
    arms = {getattr(d, "arm", None) for d in demos}
    return TaskModel(
        t=t,
        frames=names,
        gmms=gmms,
        scales=scales,
        alphas=alpha,
        gripper_gmm=gripper_gmm,
        arm=arms.pop() if len(arms) == 1 else None,
        n_demonstrations=len(demos),
        spaces=spaces,
    )
