"""The lab's relearning runs per trial beside bench_runs' eNAC; the whole lab's CPU estimated from a subset.

1. ``per-trial``: in one process with one collision-sweep thread and one BLAS thread (as a lab worker), eNAC
   with (4.12), 1,500 trials, on bench_batch's problem (the run of ``bench_runs``), then methods-60's
   thesis-setting eNAC and CMA-ES jobs (``method_job``) and our CMA-ES from a few workspace starts. Each
   prints its CPU per trial beside its floor: the CPU of the compiled collision sweep and DS loop alone (timed
   around their calls).
2. ``estimate``: every named experiment as ``studio experiment`` runs it, but its sweep cut to every k-th job
   of each setting and method (``--every``), run from scratch through the lab's pool (2 workers); the jobs'
   CPU is scaled to the whole sweep by the CPU the committed runs caches (docs/report/*/runs.jsonl) recorded
   for the same jobs (a ratio estimator: heavy and light starts weigh as in the full run), by their count
   where there is no cache; the experiment's own CPU up to its sweep is added. methods-60 runs
   ``--cmaes-runs`` CMA-ES runs per start.

Run: ``PYTHONPATH=.:benchmarks .venv/bin/python benchmarks/bench_lab.py [per-trial] [estimate NAME ...]``.
Prints figures and the load average; asserts nothing. CPU, not wall: the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

from studio.lab import exp_ch3, exp_ch45, exp_learned_ds, exp_methods, exp_stirring
from studio.lab.experiments import EXPERIMENTS
from studio.lab.sweep import JobResult, run_jobs

REPORT = Path(__file__).resolve().parents[1] / "docs" / "report"
BUDGETS = {"taguchi": 2500, "nac": 3000, "cmaes": 3000}


@contextmanager
def floors():
    """Time the compiled collision sweep and DS loop of this process: yields {"sweep": s, "ds": s} [CPU s]."""
    from studio.learn import ds_loop
    from studio.sim import compiled_sweep

    spent = {"sweep": 0.0, "ds": 0.0}
    part, loop = compiled_sweep.CompiledSweep._part, ds_loop._loop

    def timed_part(self, *args):
        start = time.process_time()
        part(self, *args)
        spent["sweep"] += time.process_time() - start

    def timed_loop():
        compiled = loop()

        def run(*args):
            start = time.process_time()
            compiled(*args)
            spent["ds"] += time.process_time() - start

        return run

    compiled_sweep.CompiledSweep._part, ds_loop._loop = timed_part, timed_loop
    try:
        yield spent
    finally:
        compiled_sweep.CompiledSweep._part, ds_loop._loop = part, loop


def per_trial(starts: int) -> None:
    """CPU per trial of bench_runs' eNAC and of methods-60's jobs, each beside its floor."""
    from bench_batch import batch
    from threadpoolctl import threadpool_limits

    from studio.lab import ch45_jobs
    from studio.lab.sweep import keyed_seed
    from studio.learn.improve.registry import run
    from studio.sim import compiled_sweep

    threadpool_limits(1)
    compiled_sweep.THREADS = 1
    problem, _ = batch()
    model = exp_ch45.fitted_model("box", 1)
    grid = ch45_jobs.workspace_starts(60)
    chosen = [round((k + 0.5) * 60 / starts) for k in range(starts)]
    cases = {
        "bench_runs: eNAC (4.12), 1500 trials": [
            lambda: run("nac", problem, 1500, 0, stop="convergence", exploration="action")
        ]
    }
    for setting, method in (("thesis", "nac"), ("thesis", "cmaes"), ("ours", "cmaes")):
        cases[f"methods-60 {setting} {method}, starts {[i + 1 for i in chosen]}"] = [
            lambda i=i, s=setting, m=method: ch45_jobs.method_job(
                model, grid[i], m, BUDGETS[m], keyed_seed(1, i, 0), s
            )
            for i in chosen
        ]
    run("nac", problem, 60, 0, exploration="action")  # compile and cache
    ch45_jobs.method_job(model, grid[0], "cmaes", 60, 1, "thesis")
    print(f"load average {os.getloadavg()[0]:.1f}; 1 sweep thread, 1 BLAS thread (as a lab worker)")
    for name, calls in cases.items():
        trials, cpu = 0, time.process_time()
        with floors() as spent:
            for call in calls:
                out = call()
                trials += out["trials"] if isinstance(out, dict) else len(out.history)
        cpu = time.process_time() - cpu
        floor = spent["sweep"] + spent["ds"]
        print(f"{name}: {trials} trials, {cpu:.2f} s CPU, {1e3 * cpu / trials:.3f} ms a trial | floor (sweep "
              f"{spent['sweep']:.2f} s + DS loop {spent['ds']:.2f} s) {1e3 * floor / trials:.3f} ms a trial, "
              f"{cpu / floor:.2f}x")  # fmt: skip


class _Cut(Exception):
    """Raised by the cut sweep with its measurement, so the experiment stops there."""

    def __init__(self, total: list, results: list[JobResult]) -> None:
        super().__init__("cut")
        self.total, self.results = total, results


def _recorded(name: str) -> dict[tuple[str, int], float]:
    """CPU [s] of each (job name, seed) in the experiment's committed runs cache, if any."""
    path = REPORT / name / "runs.jsonl"
    if not path.exists():
        return {}
    records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {(r["name"], r["seed"]): r["cpu_s"] for r in records}


def _stem(name: str) -> str:
    return name.split(" run ")[0]


def estimate(names: list[str], every: int, cmaes_runs: int) -> None:
    """Each experiment's CPU, its sweep cut to every ``every``-th job and scaled (see the module)."""

    def cut(jobs, *, workers=None, scheduler=None, on_progress=None, cache=None, run_missing=True):
        jobs, strata = list(jobs), defaultdict(list)
        for job in jobs:  # every k-th of each setting and method, at least one
            strata[(job.kwargs.get("setting"), job.kwargs.get("method"))].append(job)
        chosen = [j for group in strata.values() for j in (group[every // 2 :: every] or group[:1])]
        raise _Cut(jobs, run_jobs(chosen, workers=2))

    for module in (exp_ch3, exp_ch45, exp_learned_ds, exp_stirring):
        module.run_jobs = cut
    exp_methods.METHOD_RUNS = {**exp_methods.METHOD_RUNS, "cmaes": cmaes_runs}
    print(f"load average {os.getloadavg()[0]:.1f}; every {every}th job, 2 workers; methods-60 runs per start "
          f"{exp_methods.METHOD_RUNS}")  # fmt: skip
    grand = 0.0
    for name in names:
        own, wall = time.process_time(), time.perf_counter()
        try:
            EXPERIMENTS[name].run(Path("/tmp/bench_lab") / name, False, 2, None, 1)
            raise RuntimeError(f"{name}: no sweep")
        except _Cut as measured:
            own, wall = time.process_time() - own, time.perf_counter() - wall
            total, results = measured.total, measured.results
        recorded = _recorded(name)
        weight = defaultdict(list)
        for (job, _), cpu in recorded.items():
            weight[_stem(job)].append(cpu)
        mean = {k: sum(v) / len(v) for k, v in weight.items()}

        def w(job_name: str, mean: dict = mean) -> float:
            return mean.get(_stem(job_name), 1.0) if mean else 1.0

        measured_cpu = sum(r.cpu_s for r in results)
        scaled = measured_cpu * sum(w(j.name) for j in total) / sum(w(r.name) for r in results)
        whole = sum(recorded.values())
        by_count = measured_cpu * len(total) / len(results)
        grand += scaled + own
        groups = sorted(
            {(j.kwargs.get("setting"), j.kwargs["method"]) for j in total if "method" in j.kwargs}
        )
        for group in groups if len(groups) > 1 else []:
            mine = [r for r in results if (r.kwargs.get("setting"), r.kwargs.get("method")) == group]
            all_of = [j for j in total if (j.kwargs.get("setting"), j.kwargs.get("method")) == group]
            cpu = sum(r.cpu_s for r in mine) * sum(w(j.name) for j in all_of) / sum(w(r.name) for r in mine)
            trials, spent = sum(r.value["trials"] for r in mine), sum(r.cpu_s for r in mine)
            label = " ".join(str(g) for g in group if g)
            print(f"  {label}: {len(mine)} of {len(all_of)} runs, {spent:.1f} s CPU, "
                  f"{1e3 * spent / trials:.3f} ms a trial; scaled {cpu:.0f} s")  # fmt: skip
        cache = f"; its cache recorded {whole:.0f} s for {len(recorded)} jobs" if recorded else ""
        print(f"{name}: {len(results)} of {len(total)} jobs from scratch, {measured_cpu:.1f} s CPU "
              f"({wall:.0f} s wall); scaled {scaled:.0f} s (by count {by_count:.0f} s) + {own:.1f} s before "
              f"the sweep{cache}")  # fmt: skip
    print(f"all {len(names)}: {grand:.0f} s CPU, {grand / 120:.1f} min on 2 free cores (CPU / 2); load "
          f"average {os.getloadavg()[0]:.1f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", nargs="+", help="per-trial, and/or estimate followed by experiment names")
    parser.add_argument("--starts", type=int, default=2, help="starts per-trial runs from")
    parser.add_argument("--every", type=int, default=10, help="estimate: run every k-th job of each sweep")
    parser.add_argument("--cmaes-runs", type=int, default=10, help="estimate: CMA-ES runs per start")
    args = parser.parse_intermixed_args()
    if "per-trial" in args.what:
        per_trial(args.starts)
    if "estimate" in args.what:
        names = [n for n in args.what[args.what.index("estimate") + 1 :] if n != "per-trial"]
        estimate(names or list(EXPERIMENTS), args.every, args.cmaes_runs)


if __name__ == "__main__":
    main()
