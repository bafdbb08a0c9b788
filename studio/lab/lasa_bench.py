"""The LASA handwriting benchmark under ds-opt's protocol (Figueroa & Billard 2018): train on demos 1-4,
test on demos 5-7, the same setting for every shape, with SEDS's published means beside ours.

The methods are :mod:`studio.lab.lasa_methods`.

Data and units are the dataset's (positions [mm], velocities [mm/s]), at ds-opt's sampling: every 2nd sample
(500 per demo, dt doubled). Velocity metrics on f(x_demo) exist only for a first-order method; for the two
stateful methods (their velocity depends on time or on their own velocity) they are computed on the rollout,
time step by time step against the demo. Rollouts run 2x the demo's duration (ds-opt simulates to
convergence); the DTW distance uses the whole rollout, the swept error area its first T samples (the demo's
time base). A rollout that leaves a box 10x the data's extent stops there and counts as diverged. The
reproductions of a shape's seven demos are rolled together (one call of a method's model per step for all).
"""

import csv
import importlib.util
import time
import warnings
from argparse import Namespace
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from studio.exceptions import InvalidInput
from studio.lab.lasa import SINGLE_PATTERN_SHAPES, LasaDemo, list_shapes, load_shape
from studio.lab.lasa_methods import FITTERS, METHODS, FittedMethod
from studio.lab.metrics import direction_error, dtw_distance, swept_error_area, velocity_rmse

SEDS_PUBLISHED: dict[tuple[str, str], float] = {
    ("vel_rmse", "train"): 3.58, ("vel_rmse", "test"): 6.34,
    ("dir_err", "train"): 0.066, ("dir_err", "test"): 0.099,
    ("dtw", "train"): 2782.0, ("dtw", "test"): 3954.0,
}  # fmt: skip
"""SEDS on the 26 single-pattern shapes, means of 10 runs (as published with SEDS; docs/algorithms.md)."""

SAMPLE_STEP = 2  # ds-opt's sub-sampling of LASA
TRAIN, TEST = range(4), range(4, 7)  # ds-opt's split: demos 1-4 train, 5-7 test
HORIZON = 2.0  # rollout length in demo durations
METRICS = ("vel_rmse_field", "dir_err_field", "vel_rmse_rollout", "dir_err_rollout", "dtw", "sea")
ProgressCallback = Callable[[int, int, dict[str, Any]], None]


@dataclass(frozen=True)
class LasaResults:
    """Outcome of :func:`run_lasa_benchmark`.

    ``rows``: one dict per (shape, method, split) with :data:`METRICS`, ``n_components``, ``diverged`` and
    ``seed``; ``summary``: the means over shapes per (method, split, set), set "26 single" or "all";
    ``files``: what was written to the output folder.
    """

    rows: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    seed: int
    shapes: tuple[str, ...]
    methods: tuple[str, ...]
    wall_time_s: float
    files: dict[str, Path]


def evaluate_shape(
    data_dir: str | Path, shape: str, methods: Sequence[str], seed: int
) -> list[dict[str, Any]]:
    """Fit each method on demos 1-4 of ``shape`` and score it on the train and test demos (one row each).

    The seven reproductions are rolled together, to the longest horizon, and each is cut at its own."""
    demos = [d.subsample(SAMPLE_STEP) for d in load_shape(data_dir, shape)]
    bound = 10.0 * max(np.max(np.abs(d.pos)) for d in demos)
    horizons = [int(HORIZON * (len(d.pos) - 1)) for d in demos]  # T: the last velocity sample is padding
    rows = []
    for method in methods:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            fitted = FITTERS[method]([demos[n] for n in TRAIN], seed)
        positions, velocities, diverged = fitted.rollout(demos, max(horizons), bound)
        for split, indices in (("train", TRAIN), ("test", TEST)):
            rolled = [(positions[n, : horizons[n] + 1], velocities[n, : horizons[n] + 1]) for n in indices]
            scores = _score(fitted, [demos[n] for n in indices], rolled)
            scores["diverged"] = int(np.sum(diverged[list(indices)]))
            rows.append({"shape": shape, "method": method, "split": split} | scores
                        | {"n_components": fitted.n_components, "seed": seed})  # fmt: skip
    return rows


def _score(
    fitted: FittedMethod, demos: Sequence[LasaDemo], rolled: Sequence[tuple[np.ndarray, np.ndarray]]
) -> dict[str, Any]:
    """Metrics over the demos of one split and their reproductions ``rolled`` (positions, velocities):
    velocity ones over all samples, DTW and area per demo, meaned."""
    field_v, rollout_v, demo_v, dtw, sea = [], [], [], [], []
    for demo, (positions, velocities) in zip(demos, rolled, strict=True):
        T = len(demo.pos) - 1
        demo_v.append(demo.vel[:T])
        rollout_v.append(velocities[1 : T + 1])
        if fitted.field is not None:
            field_v.append(fitted.field(demo.pos[:T]))
        dtw.append(dtw_distance(positions, demo.pos))
        sea.append(swept_error_area(positions[: T + 1], demo.pos))
    v, r = np.concatenate(demo_v), np.concatenate(rollout_v)
    f = np.concatenate(field_v) if field_v else None
    return {
        "vel_rmse_field": velocity_rmse(f, v) if f is not None else float("nan"),
        "dir_err_field": direction_error(f, v) if f is not None else float("nan"),
        "vel_rmse_rollout": velocity_rmse(r, v),
        "dir_err_rollout": direction_error(r, v),
        "dtw": float(np.mean(dtw)),
        "sea": float(np.mean(sea)),
    }


def _job(data_dir: str, shape: str, methods: tuple[str, ...], seed: int) -> list[dict[str, Any]]:
    """:func:`evaluate_shape` on one BLAS thread: its matrices are small, and more threads only contend
    (the peer's EM fit of one shape took 16 s instead of 0.9 s on a loaded 2-core machine)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return evaluate_shape(data_dir, shape, methods, seed)


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Means over shapes per (method, split) for the 26 single-pattern shapes and for all shapes given.

    Also the median over shapes of the DTW distance, which a few diverged rollouts do not dominate; and the
    number of diverged rollouts (:class:`~studio.lab.lasa_methods.FittedMethod`).
    """
    out = []
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for subset, keep in (("26 single", set(SINGLE_PATTERN_SHAPES)), ("all", None)):
        for method in methods:
            for split in ("train", "test"):
                sel = [r for r in rows if r["method"] == method and r["split"] == split]
                sel = [r for r in sel if keep is None or r["shape"] in keep]
                if sel:
                    means = {m: float(np.mean([r[m] for r in sel])) for m in METRICS}
                    means["dtw_median"] = float(np.median([r["dtw"] for r in sel]))  # robust to divergence
                    out.append({"set": subset, "method": method, "split": split, "n_shapes": len(sel),
                                "diverged": int(sum(r["diverged"] for r in sel))} | means)  # fmt: skip
    return out


def markdown_table(summary: Sequence[dict[str, Any]], subset: str) -> str:
    """The overall table of one ``subset`` ("26 single" or "all") with SEDS's published means beside it."""
    head = ("| method | split | shapes | vel RMSE f(x) | vel RMSE rollout | dir err f(x) | dir err rollout "
            "| DTW | DTW median | swept area | diverged |\n" + "|---" * 11 + "|\n")  # fmt: skip
    lines = []
    for split in ("train", "test"):
        s = {k: SEDS_PUBLISHED[(k, split)] for k in ("vel_rmse", "dir_err", "dtw")}
        lines.append(f"| SEDS (published) | {split} | 26 | {s['vel_rmse']:.2f} | - | {s['dir_err']:.3f} | - "
                     f"| {s['dtw']:.0f} | - | - | - |")  # fmt: skip
    for r in summary:
        if r["set"] == subset:
            lines.append(
                f"| {METHODS[r['method']]} | {r['split']} | {r['n_shapes']} | {_fmt(r['vel_rmse_field'], 2)} "
                f"| {r['vel_rmse_rollout']:.2f} | {_fmt(r['dir_err_field'], 3)} | {r['dir_err_rollout']:.3f} "
                f"| {r['dtw']:.0f} | {r['dtw_median']:.0f} | {r['sea']:.0f} | {r['diverged']} |"
            )
    return head + "\n".join(lines) + "\n"


def _fmt(value: float, digits: int) -> str:
    return "-" if np.isnan(value) else f"{value:.{digits}f}"


def run_lasa_benchmark(
    data_dir: str | Path,
    out_dir: str | Path | None,
    shapes: Sequence[str] | None = None,
    methods: Sequence[str] | None = None,
    workers: int = 1,
    seed: int = 0,
    on_progress: ProgressCallback | None = None,
) -> LasaResults:
    """Run the benchmark and write ``lasa_shapes.csv``, ``lasa_overall.csv`` and ``lasa.md`` to ``out_dir``.

    Parameters
    ----------
    data_dir : path
        Folder of the LASA .mat files (read in place, never copied).
    out_dir : path or None
        Output folder, created if needed; None writes nothing.
    shapes : sequence of str, optional
        Default: every shape present in ``data_dir``.
    methods : sequence of str, optional
        Keys of :data:`METHODS`; default all (``gmr_ds`` only where the ``gmr`` package is installed).
    workers : int, default=1
        Processes; shapes are shared out over a process pool when > 1.
    seed : int, default=0
        Seed of every EM initialisation; recorded in each row (same seed, same numbers).
    on_progress : callable, optional
        ``on_progress(done, total, {"shape": name})`` after each shape.
    """
    available = list_shapes(data_dir)
    shapes = tuple(available if shapes is None else shapes)
    peer_installed = importlib.util.find_spec("gmr") is not None
    methods = (
        tuple(m for m in METHODS if peer_installed or m != "gmr_ds") if methods is None else tuple(methods)
    )
    if "gmr_ds" in methods and not peer_installed:
        raise InvalidInput("methods: gmr_ds needs the PyPI package gmr (pip install gmr)", field="methods")
    for name in shapes:
        if name not in available:
            raise InvalidInput(f"shapes: {name!r} is not one of {', '.join(available)}", field="shapes")
    for name in methods:
        if name not in METHODS:
            raise InvalidInput(f"methods: {name!r} is not one of {', '.join(METHODS)}", field="methods")
    if not (isinstance(workers, int) and workers >= 1):
        raise InvalidInput(f"workers must be an int >= 1, got {workers!r}", field="workers")
    start = time.perf_counter()
    by_shape: dict[str, list[dict[str, Any]]] = {}
    if workers == 1:
        for done, name in enumerate(shapes, 1):
            by_shape[name] = _job(str(data_dir), name, methods, seed)
            if on_progress is not None:
                on_progress(done, len(shapes), {"shape": name})
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(shapes))) as pool:
            futures = {pool.submit(_job, str(data_dir), name, methods, seed): name for name in shapes}
            for done, future in enumerate(as_completed(futures), 1):
                by_shape[futures[future]] = future.result()
                if on_progress is not None:
                    on_progress(done, len(shapes), {"shape": futures[future]})
    rows = [row for name in shapes for row in by_shape[name]]
    summary = summarise(rows)
    wall = time.perf_counter() - start
    files = {} if out_dir is None else _write(Path(out_dir), rows, summary, seed, wall)
    return LasaResults(rows, summary, seed, shapes, methods, wall, files)


def _write(
    out: Path, rows: Sequence[dict[str, Any]], summary: Sequence[dict[str, Any]], seed: int, wall: float
) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "shapes": out / "lasa_shapes.csv",
        "overall": out / "lasa_overall.csv",
        "markdown": out / "lasa.md",
    }
    for key, table in (("shapes", rows), ("overall", summary)):
        with files[key].open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(table[0]))
            writer.writeheader()
            writer.writerows(table)
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    text = [
        "# LASA handwriting benchmark\n",
        f"ds-opt protocol: train on demos 1-4, test on 5-7, every {SAMPLE_STEP}nd sample; units mm, mm/s; "
        f"seed {seed}; {len(shapes)} shapes; wall time {wall:.0f} s.\n"
        "f(x): velocity of a first-order field at the demo's positions (as SEDS's figures); rollout: "
        "velocity of the reproduction started at rest at the demo's start, step by step against the demo. "
        "DTW: sum of Euclidean distances along the warping path (not normalised). Swept area in mm^2.\n",
        "## Mean over the 26 single-pattern shapes\n",
        markdown_table(summary, "26 single"),
        "## Mean over all shapes run\n",
        markdown_table(summary, "all"),
    ]
    files["markdown"].write_text("\n".join(text))
    return files


def main_lasa(args: Namespace, on_progress: ProgressCallback | None = None) -> int:
    """``studio bench lasa``: run the benchmark from parsed arguments, print the tables; exit status 0.

    ``args`` has ``data`` (folder), ``out`` (folder), ``shapes`` and ``methods`` (comma-separated or None),
    ``workers`` (int) and ``seed`` (int); ``on_progress(done, total, info)`` defaults to a line per shape.
    """
    import sys

    def progress(done: int, total: int, info: dict[str, Any]) -> None:
        print(f"[{done}/{total}] {info['shape']}", file=sys.stderr, flush=True)

    results = run_lasa_benchmark(
        args.data,
        args.out,
        shapes=args.shapes.split(",") if args.shapes else None,
        methods=args.methods.split(",") if args.methods else None,
        workers=args.workers,
        seed=args.seed,
        on_progress=on_progress or progress,
    )
    print(markdown_table(results.summary, "26 single"))
    print(f"wall time {results.wall_time_s:.1f} s; seed {results.seed}; written: "
          + ", ".join(str(p) for p in results.files.values()))  # fmt: skip
    return 0
