"""The chapter 4-5 sweep jobs build their world once per process and give the results of a fresh world."""

import numpy as np
import pytest

from studio.arm.reaching import REWARD_THRESHOLD
from studio.arm.rollout import relearning_problem
from studio.lab import ch45_jobs
from studio.lab.settings import THESIS
from studio.learn.improve.registry import run
from studio.sim import world as world_module
from studio.tasks import box


@pytest.fixture(scope="module")
def model() -> dict:
    return ch45_jobs.box_model(4, 1)


@pytest.fixture(scope="module")
def starts() -> list[list[float]]:
    return ch45_jobs.workspace_starts(3)


def test_jobs_compile_the_world_once_per_process(model, starts, monkeypatch) -> None:
    built = []
    init = world_module.World.__init__

    def counted(self, *args, **kwargs):
        built.append(1)
        init(self, *args, **kwargs)

    monkeypatch.setattr(world_module.World, "__init__", counted)
    for i, method in enumerate(["nac", "cmaes", "taguchi"]):
        ch45_jobs.method_job(model, starts[i], method, 30, seed=i, setting="thesis")
    ch45_jobs.nac_start_job(model, starts[0], 1, "distance", 20, seed=3)
    ch45_jobs.nac_start_job(model, starts[1], 2, "convergence", 20, seed=4, setting="thesis")
    assert len(built) <= 1  # each job built its own world before


@pytest.mark.parametrize("method", ["nac", "cmaes", "taguchi"])
def test_a_job_on_a_lent_world_equals_a_run_on_a_fresh_one(model, starts, method) -> None:
    for start in starts[:2]:  # the second job's world is lent, reset from the first's
        job = ch45_jobs.method_job(model, start, method, 120, seed=7, setting="thesis")
        scene = box.default_scene(ch45_jobs.ROBOT, ch45_jobs.ARM)
        fresh = relearning_problem(
            ch45_jobs.ROBOT, ch45_jobs.ARM, scene, model=model, start=np.asarray(start), tau=THESIS.tau
        )
        options = {
            "nac": {**THESIS.nac, **THESIS.nac_convergence},
            "taguchi": dict(THESIS.taguchi),
            "cmaes": {k: THESIS.taguchi[k] for k in ("tolerance", "range_tolerance")},
        }[method]
        result = run(method, fresh, 120, 7, stop="convergence", threshold=REWARD_THRESHOLD, **options)
        assert job == ch45_jobs._summary(result)  # bit for bit
