"""CMA-ES (pycma) on the same parameters and fitness: the modern baseline the thesis did not have.

The search runs in coordinates scaled to the bounds, z = (theta - lower) / (upper - lower) in [0, 1], so one
sigma0 fits parameters of any units; costs are the fitness |r| (4.40-4.41), minimised. Each generation is
one :meth:`~studio.learn.improve.recorder.Recorder.iteration`: a stopping rule ends the run after it.
"""

from __future__ import annotations

import numpy as np

from studio.exceptions import InvalidInput
from studio.learn.improve.recorder import Recorder
from studio.learn.rewards import fitness


def run_cmaes(
    recorder: Recorder,
    *,
    sigma0: float = 0.2,
    popsize: int | None = None,
    tolerance: float = 0.05,
    range_tolerance: float = 1e-3,
) -> str:
    """CMA-ES generations until they converge, pycma stops or a stopping rule ends the run after a generation.

    Parameters
    ----------
    sigma0 : float, default=0.2
        Initial step size as a fraction of each parameter's range, in (0, 1].
    popsize : int, optional
        Population per generation; pycma's default 4 + floor(3 ln P).
    tolerance : float, default=0.05
        F: converged when the best fitness of a generation differs from the last one's by less (as 4.48)...
    range_tolerance : float in [0, 1], default=1e-3
        ... and the step sigma max_i sqrt(C_ii) has shrunk below this fraction of sigma0 (as Taguchi's
        R_q / R_1); 0 leaves only pycma's own criteria.

    Returns
    -------
    str
        "converged" when the test above or pycma's own criteria stop it; other endings come from the recorder.
    """
    import cma  # pycma, imported on the first run: the server's start-up does not pay for it

    if not 0.0 < sigma0 <= 1.0:
        raise InvalidInput(
            f"sigma0 must be in (0, 1] (fraction of the range), got {sigma0!r}", field="sigma0"
        )
    if not 0.0 <= range_tolerance <= 1.0:
        raise InvalidInput(
            f"range_tolerance must be in [0, 1], got {range_tolerance!r}", field="range_tolerance"
        )
    if popsize is not None and popsize < 2:
        raise InvalidInput(f"popsize must be >= 2, got {popsize!r}", field="popsize")
    lower, upper = recorder.lower, recorder.upper
    span = upper - lower
    start = np.clip((np.asarray(recorder.problem.initial_parameters(), dtype=float) - lower) / span, 0.0, 1.0)
    options = {
        "seed": int(recorder.rng.integers(1, 2**31 - 1)),  # cma reads 0 as "seed from the clock"
        "bounds": [0.0, 1.0],
        "verbose": -9,
    }
    if popsize is not None:
        options["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(start, sigma0, options)
    previous: float | None = None
    while not es.stop():
        with recorder.iteration():  # a stopping rule ends the run after the whole generation
            population = np.array(es.ask())
            rollouts = recorder.evaluate_batch(lower + population * span)
            costs = [fitness(r.reward) for r in rollouts]
            es.tell(list(population), costs)
            best = min(costs)
            steady = previous is not None and abs(best - previous) < tolerance  # as (4.48)
            step = es.sigma * float(np.max(es.sigma_vec.scaling * np.sqrt(es.dC))) / sigma0
            if steady and step < range_tolerance:
                return recorder.converged()
        previous = best
    return recorder.converged()
