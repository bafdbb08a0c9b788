"""The arrays of a joint trajectory played back on the simulated arm (``World.playback``): the servo
commands at every physics step, and the steps and hand positions that match the trajectory's samples."""

from __future__ import annotations

import numpy as np

from studio.sim.playback import Player
from studio.sim.sampler import TIMESTEP


def control_schedule(ctrl: np.ndarray, actuator: np.ndarray, q: np.ndarray, dt: float) -> np.ndarray:
    """``ctrl`` (nu,) repeated at every physics step (S, nu) of the trajectory ``q`` (T, n) sampled every
    ``dt`` [s], the arm's ``actuator`` columns interpolated linearly between the samples."""
    times = np.arange(len(q)) * dt
    n_physics = round(times[-1] / TIMESTEP)
    taus = np.arange(1, n_physics + 1) * TIMESTEP
    schedule = np.tile(ctrl, (n_physics, 1))
    schedule[:, actuator] = np.column_stack([np.interp(taus, times, column) for column in q.T])
    return schedule


def sampled_steps(count: int, dt: float, n_physics: int) -> np.ndarray:
    """The physics steps (from 1) at which the ``count`` samples every ``dt`` [s] fall."""
    samples = np.unique(np.round(np.arange(count) * dt / TIMESTEP).astype(int))
    return samples[(samples >= 1) & (samples <= n_physics)]


def sampled_hand(
    player: Player, sensed: np.ndarray, samples: np.ndarray, n_physics: int, final: np.ndarray
) -> np.ndarray:
    """The hand (len(samples) + 1, 3) [m] at the start and after each sampled step: the sensor readings
    give the hand at the start of a step, so the last step's hand is ``final``."""
    hand = np.empty((len(samples) + 1, 3))
    hand[0] = player.hand(sensed[:1])[0]
    hand[1:][samples < n_physics] = player.hand(sensed[samples[samples < n_physics]])
    if len(samples) and samples[-1] == n_physics:
        hand[-1] = final
    return hand
