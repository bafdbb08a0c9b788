"""The three methods of the LASA benchmark (:mod:`studio.lab.lasa_bench`): fit on training demos, roll out.

Methods (:data:`METHODS`, fitted by :data:`FITTERS`):

- ``gmr_vite``: time-indexed GMR + VITE (thesis 4.4): a GMM on [t, xi] (each demo's time scaled to the mean
  duration), the derivative of its GMR mean is the velocity profile xi.^m that modulates the VITE DS (4.1-4.3,
  gamma version 2, tau = 35, alpha = 10, beta = 2.5 [1/s]) towards the origin; the reproduction starts at
  rest at each demo's start.
- ``learned_ds``: the learned DS of 5.4: a GMM on [xi, xi., xi..] (no time column, K by BIC), the acceleration
  by GMR given [xi; xi.] (5.8), integrated step by step from rest (5.5).
- ``gmr_ds``: the peer baseline, a first-order DS xi. = E[xi. | xi] by GMR, fitted with the maintained
  ``gmr`` package (A. Fabisch, PyPI ``gmr``) and its conditional mean evaluated on the fitted parameters; it
  is SEDS without SEDS's stability constraints.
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
Rollout = Callable[[Sequence[LasaDemo], int, float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class FittedMethod:
    """A fitted method: ``rollout(demos, n_steps, bound)`` -> positions, velocities (B, n_steps+1, d) and
    ``diverged`` (B,) of the B reproductions from the demos' starts at rest, each at its demo's dt, rolled
    together; a reproduction that leaves |xi|_inf <= bound stops there (held, at zero velocity).
    ``field(x) -> xi.`` for a first-order method, else None."""

    rollout: Rollout
    field: Callable[[np.ndarray], np.ndarray] | None
    n_components: int


def roll_together(step: Step, x0: np.ndarray, n_steps: int, bound: float) -> tuple[np.ndarray, ...]:
    """Run ``step(x (B, d), v (B, d)) -> (x, v)`` from rest for B systems at once; a system whose next
    state leaves |x|_inf <= bound (or is not finite) is held where it was, at zero velocity, from then on.
    Returns positions, velocities (B, n_steps+1, d) and diverged (B,)."""
    x, v = np.array(x0, dtype=float), np.zeros_like(x0, dtype=float)
    positions, velocities = np.empty((n_steps + 1, *x.shape)), np.zeros((n_steps + 1, *x.shape))
    positions[0] = x
    held = np.zeros(len(x), dtype=bool)
    for k in range(1, n_steps + 1):
        with np.errstate(all="ignore"):
            x_new, v_new = step(x, v)
            out = ~(np.all(np.isfinite(x_new), axis=1) & (np.max(np.abs(x_new), axis=1) <= bound))
        held |= out
        x = np.where(held[:, None], x, x_new)
        v = np.where(held[:, None], 0.0, v_new)
        positions[k], velocities[k] = x, v
    return positions.swapaxes(0, 1), velocities.swapaxes(0, 1), held


def held_outside(
    positions: np.ndarray, velocities: np.ndarray, bound: float
) -> tuple[np.ndarray, np.ndarray, bool]:
    """One rollout (S+1, d) held from the first state after the start that leaves |x|_inf <= bound (or is
    not finite), as :func:`roll_together` holds it step by step."""
    with np.errstate(all="ignore"):
        out = ~(np.all(np.isfinite(positions), axis=1) & (np.max(np.abs(positions), axis=1) <= bound))
    out[0] = False
    if not np.any(out):
        return positions, velocities, False
    k = int(np.argmax(out))
    positions, velocities = positions.copy(), velocities.copy()
    positions[k:], velocities[k:] = positions[k - 1], 0.0
    return positions, velocities, True


def fit_gmr_vite(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``gmr_vite``: GMM on [t, xi] (K by BIC, EM seeded by ``seed``), GMR velocity profile into VITE."""
    duration = float(np.mean([d.t[-1] for d in train]))
    gmm = GMM("auto", random_state=seed).fit_demonstrations(
        None, [(d.t / d.t[-1] * duration, d.pos) for d in train]
    )
    trajectory = condition(gmm, [0], [1, 2])

    def rollout(demos: Sequence[LasaDemo], n_steps: int, bound: float) -> tuple[np.ndarray, ...]:
        rolled = []
        for demo in demos:  # Each at its own dt: one compiled run each (ModulatedDS.run).
            t = np.arange(0.0, duration + 0.5 * demo.dt, demo.dt)
            profile = np.gradient(trajectory.predict(t).mean, demo.dt, axis=0)  # xi.^m (4.3)
            ds = ModulatedDS(modulation=profile, dt=demo.dt)
            run = ds.run(ds.initial_state(demo.pos[0]), np.zeros(2), n_steps)
            rolled.append(held_outside(run.position, run.velocity, bound))
        positions, velocities, diverged = zip(*rolled, strict=True)
        return np.array(positions), np.array(velocities), np.array(diverged)

    return FittedMethod(rollout, None, gmm.n_components_)


def fit_learned_ds(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``learned_ds``: GMM on [xi, xi., xi..] (K by BIC, EM seeded by ``seed``), the DS of (5.5)-(5.8)."""
    X = np.concatenate([np.column_stack([d.pos, d.vel, np.gradient(d.vel, d.dt, axis=0)]) for d in train])
    groups = np.concatenate([np.full(len(d.pos), n) for n, d in enumerate(train)])
    gmm = GMM("auto", time_column=None, random_state=seed).fit(X, groups=groups)
    goal = Context(np.zeros(2))

    def rollout(demos: Sequence[LasaDemo], n_steps: int, bound: float) -> tuple[np.ndarray, ...]:
        ds = LearnedDS(gmm, dt=demos[0].dt)
        dt = np.array([[d.dt] for d in demos])

        def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            v = v + dt * ds.acceleration(ds.initial_state(x, v), goal)  # semi-implicit Euler (5.5), dt (B, 1)
            return x + dt * v, v

        return roll_together(step, np.array([d.pos[0] for d in demos]), n_steps, bound)

    return FittedMethod(rollout, None, gmm.n_components_)


def fit_gmr_ds(train: Sequence[LasaDemo], seed: int) -> FittedMethod:
    """``gmr_ds``: the gmr package's GMM on [xi, xi.] (GMR_DS_COMPONENTS states), xi. = E[xi. | xi].

    The package fits the model; its conditional mean is evaluated by :func:`studio.learn.gmr.condition`
    on the fitted priors, means and covariances, equal to the package's ``predict`` to rounding (1e-15)
    and about 25x faster (the package recomputes each state's regression at every call)."""
    import gmr  # The peer's own package (PyPI gmr), only needed for this method.

    X = np.concatenate([np.column_stack([d.pos, d.vel]) for d in train])
    model = gmr.GMM(n_components=GMR_DS_COMPONENTS, random_state=seed).from_samples(X, init_params="kmeans++")
    conditional = condition(GMM.from_parameters(model.priors, model.means, model.covariances), [0, 1], [2, 3])

    def field(x: np.ndarray) -> np.ndarray:
        return conditional.predict(x).mean

    def rollout(demos: Sequence[LasaDemo], n_steps: int, bound: float) -> tuple[np.ndarray, ...]:
        dt = np.array([[d.dt] for d in demos])

        def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            v = field(x)  # one GMR of the B systems
            return x + dt * v, v

        return roll_together(step, np.array([d.pos[0] for d in demos]), n_steps, bound)

    return FittedMethod(rollout, field, GMR_DS_COMPONENTS)


FITTERS: dict[str, Callable[[Sequence[LasaDemo], int], FittedMethod]] = {
    "gmr_vite": fit_gmr_vite,
    "learned_ds": fit_learned_ds,
    "gmr_ds": fit_gmr_ds,
}
