"""The three methods of the LASA benchmark (:mod:`studio.lab.lasa_bench`): fit on training demos, roll out.

Methods (:data:`METHODS`, fitted by :data:`FITTERS`):

- ``gmr_vite``: time-indexed GMR + VITE (thesis 4.4): a GMM on [t, xi] (each demo's time scaled to the mean
  duration), the derivative of its GMR mean is the velocity profile xi.^m that modulates the VITE DS (4.1-4.3,
  gamma version 2, tau = 35, alpha = 10, beta = 2.5 [1/s]) towards the origin; the reproduction starts at
  rest at each demo's start.
- ``learned_ds``: the learned DS of 5.4: a GMM on [xi, xi., xi..] (no time column, K by BIC), the acceleration
  by GMR given [xi; xi.] (5.8), integrated step by step from rest (5.5).
- ``gmr_ds``: the peer baseline, a first-order DS xi. = E[xi. | xi] by GMR, fitted and evaluated with the
  maintained ``gmr`` package (A. Fabisch, PyPI ``gmr``); it is SEDS without SEDS's stability constraints.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from studio.lab.lasa import LasaDemo
from studio.learn.dynamics import Context, ModulatedDS
from studio.learn.gmm import GMM
from studio.learn.gmr import condition
from studio.learn.learned_ds import LearnedDS

METHODS: dict[str, str] = {
    "gmr_vite": "time-indexed GMR + VITE (4.4)",
    "learned_ds": "learned DS, GMM on [xi, xi., xi..] (5.4)",
    "gmr_ds": "first-order GMR DS xi -> xi. (gmr package)",
}
GMR_DS_COMPONENTS = 8  # K of the peer (the gmr package has no model selection)
Step = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class FittedMethod:
    """A fitted method: ``stepper(demo)`` is the step ``(xi, xi.) -> (xi, xi.)`` of a rollout from that
    demo's start at its dt; ``field(x) -> xi.`` for a first-order method, else None."""

    stepper: Callable[[LasaDemo], Step]
    field: Callable[[np.ndarray], np.ndarray] | None
    n_components: int


def fit_gmr_vite(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``gmr_vite``: GMM on [t, xi] (K by BIC, EM seeded by ``seed``), GMR velocity profile into VITE."""
    duration = float(np.mean([d.t[-1] for d in train]))
    gmm = GMM("auto", random_state=seed).fit_demonstrations(
        None, [(d.t / d.t[-1] * duration, d.pos) for d in train]
    )
    trajectory = condition(gmm, [0], [1, 2])

    def stepper(demo: LasaDemo) -> Step:
        t = np.arange(0.0, duration + 0.5 * demo.dt, demo.dt)
        profile = np.gradient(trajectory.predict(t).mean, demo.dt, axis=0)  # xi.^m (4.3)
        ds, goal = ModulatedDS(modulation=profile, dt=demo.dt), Context(np.zeros(2))
        state = ds.initial_state(demo.pos[0])

        def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            nonlocal state
            state = ds.step(state, goal)
            return state.position, state.velocity

        return step

    return FittedMethod(stepper, None, gmm.n_components_)


def fit_learned_ds(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``learned_ds``: GMM on [xi, xi., xi..] (K by BIC, EM seeded by ``seed``), the DS of (5.5)-(5.8)."""
    X = np.concatenate([np.column_stack([d.pos, d.vel, np.gradient(d.vel, d.dt, axis=0)]) for d in train])
    groups = np.concatenate([np.full(len(d.pos), n) for n, d in enumerate(train)])
    gmm = GMM("auto", time_column=None, random_state=seed).fit(X, groups=groups)
    goal = Context(np.zeros(2))

    def stepper(demo: LasaDemo) -> Step:
        ds = LearnedDS(gmm, dt=demo.dt)

        def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            state = ds.step(ds.initial_state(x, v), goal)
            return state.position, state.velocity

        return step

    return FittedMethod(stepper, None, gmm.n_components_)


def fit_gmr_ds(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``gmr_ds``: the gmr package's GMM on [xi, xi.] (GMR_DS_COMPONENTS states), xi. = E[xi. | xi]."""
    import gmr  # The peer's own package (PyPI gmr), only needed for this method.

    X = np.concatenate([np.column_stack([d.pos, d.vel]) for d in train])
    model = gmr.GMM(n_components=GMR_DS_COMPONENTS, random_state=seed).from_samples(X, init_params="kmeans++")
    position = np.array([0, 1])

    def field(x: np.ndarray) -> np.ndarray:
        return model.predict(position, x)

    def stepper(demo: LasaDemo) -> Step:
        def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            v = field(x[None])[0]
            return x + demo.dt * v, v

        return step

    return FittedMethod(stepper, field, GMR_DS_COMPONENTS)


FITTERS: dict[str, Callable[[Sequence[LasaDemo], int], FittedMethod]] = {
    "gmr_vite": fit_gmr_vite,
    "learned_ds": fit_learned_ds,
    "gmr_ds": fit_gmr_ds,
}
