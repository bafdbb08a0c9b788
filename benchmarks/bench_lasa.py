"""LASA handwriting benchmark: every shape, ds-opt's protocol, our methods next to SEDS's published means.

Run: ``.venv/bin/python benchmarks/bench_lasa.py [DATA_DIR] [OUT_DIR]`` (defaults: ../shared/datasets/lasa and
out/lasa, git-ignored). Prints the overall tables and the wall time; asserts nothing.
"""

import sys
import time
from pathlib import Path

from studio.lab.lasa_bench import markdown_table, run_lasa_benchmark

_ROOT = Path(__file__).resolve().parents[1]
_DATA = _ROOT.parent / "shared" / "datasets" / "lasa"
_OUT = _ROOT / "out" / "lasa"  # git-ignored


def main(data_dir: Path = _DATA, out_dir: Path = _OUT, workers: int = 2) -> None:
    """Run all shapes with ``workers`` processes and print the tables (26 single-pattern shapes, all 30)."""
    start = time.perf_counter()
    results = run_lasa_benchmark(
        data_dir,
        out_dir,
        workers=workers,
        seed=0,
        on_progress=lambda done, total, info: print(f"[{done}/{total}] {info['shape']}", flush=True),
    )
    print("\nMean over the 26 single-pattern shapes (SEDS's published means first):")
    print(markdown_table(results.summary, "26 single"))
    print("Mean over all 30 shapes:")
    print(markdown_table(results.summary, "all"))
    print(f"wall time {time.perf_counter() - start:.1f} s with {workers} workers; seed {results.seed}")
    print("written:", ", ".join(str(p) for p in results.files.values()))


if __name__ == "__main__":
    main(*(Path(a) for a in sys.argv[1:3]))
