"""LASA benchmark: metrics on hand-made curves, the loader on the real dataset, the methods on synthetic
demos (rolled together as alone), a reduced benchmark run."""

from argparse import Namespace
from pathlib import Path

import numpy as np
import pytest

from studio.exceptions import InvalidInput, NotFound
from studio.lab.lasa import SHAPES, SINGLE_PATTERN_SHAPES, LasaDemo, check_data_dir, list_shapes, load_shape
from studio.lab.lasa_bench import METRICS, main_lasa, run_lasa_benchmark
from studio.lab.lasa_methods import FITTERS, GMR_DS_COMPONENTS, held_outside, roll_together
from studio.lab.metrics import direction_error, dtw_distance, resample, swept_error_area, velocity_rmse

LASA = Path("/work/shared/datasets/lasa")
needs_lasa = pytest.mark.skipif(
    not (LASA / "Sshape.mat").is_file(), reason=f"LASA dataset not found at {LASA} (it is never copied here)"
)


def line(offset: float = 0.0, n: int = 50, length: float = 10.0) -> np.ndarray:
    s = np.linspace(0.0, length, n)
    return np.column_stack([s, np.full(n, offset)])


# ---------------------------------------------------------------------------------------------- metrics
def test_identical_curves_have_zero_error() -> None:
    curve = np.column_stack([np.cos(np.linspace(0, 3, 80)), np.sin(np.linspace(0, 3, 80))])
    velocity = np.gradient(curve, axis=0)
    assert velocity_rmse(velocity, velocity) == 0.0
    assert direction_error(velocity, velocity) == pytest.approx(0.0, abs=1e-12)
    assert dtw_distance(curve, curve) == 0.0
    assert swept_error_area(curve, curve) == 0.0


def test_parallel_offset_sweeps_length_times_offset() -> None:
    assert swept_error_area(line(0.5), line(0.0)) == pytest.approx(10.0 * 0.5)
    assert swept_error_area(line(-2.0, n=30), line(0.0, n=70)) == pytest.approx(10.0 * 2.0)  # resampled
    assert dtw_distance(line(0.5), line(0.0)) == pytest.approx(50 * 0.5)  # summed, 50 matched pairs


def test_reversed_field_has_direction_error_two_and_known_rmse() -> None:
    rng = np.random.default_rng(0)
    v = rng.normal(size=(40, 2))
    assert direction_error(-v, v) == pytest.approx(2.0)
    assert direction_error(v @ np.array([[0.0, -1.0], [1.0, 0.0]]), v) == pytest.approx(1.0)  # orthogonal
    assert velocity_rmse(-v, v) == pytest.approx(2.0 * np.sqrt(np.mean(np.sum(v**2, axis=1))))
    assert velocity_rmse(v + [3.0, 4.0], v) == pytest.approx(5.0)


def test_zero_demonstrated_velocities_are_left_out() -> None:
    v = np.array([[1.0, 0.0], [0.0, 0.0]])
    assert direction_error(np.array([[1.0, 0.0], [5.0, 5.0]]), v) == 0.0
    with pytest.raises(InvalidInput, match="non-zero"):
        direction_error(v, np.zeros((2, 2)))


def test_metric_inputs_are_validated() -> None:
    with pytest.raises(InvalidInput, match="same|shape"):
        velocity_rmse(np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(InvalidInput, match="planar"):
        swept_error_area(np.zeros((5, 3)), np.zeros((5, 3)))
    np.testing.assert_allclose(resample(line(n=3), 5)[:, 0], [0.0, 2.5, 5.0, 7.5, 10.0])


# ----------------------------------------------------------------------------------------------- loader
def test_missing_folder_is_named(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="no_such_folder"):
        check_data_dir(tmp_path / "no_such_folder")
    with pytest.raises(InvalidInput, match="holds none"):
        list_shapes(tmp_path)


@needs_lasa
def test_loader_reads_seven_demos_ending_at_the_origin() -> None:
    assert list_shapes(LASA) == list(SHAPES) and len(SINGLE_PATTERN_SHAPES) == 26
    demos = load_shape(LASA, "Sshape")
    assert len(demos) == 7
    for demo in demos:
        assert demo.pos.shape == demo.vel.shape == demo.acc.shape == (1000, 2)
        assert demo.t.shape == (1000,) and demo.t[0] == 0.0 and np.all(np.diff(demo.t) > 0)
        np.testing.assert_allclose(demo.pos[-1], 0.0, atol=1e-9)
        np.testing.assert_allclose(np.diff(demo.pos, axis=0) / demo.dt, demo.vel[:-1], rtol=1e-6, atol=1e-6)
    half = demos[0].subsample(2)
    assert len(half.pos) == 500 and half.dt == pytest.approx(2 * demos[0].dt)
    with pytest.raises(NotFound, match="Sshape"):
        load_shape(LASA, "NoShape")


# ---------------------------------------------------------------------------------------------- benchmark
@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("lasa")
    return run_lasa_benchmark(LASA, out, shapes=["PShape", "Spoon"], workers=2, seed=3), out


@needs_lasa
def test_reduced_benchmark_gives_finite_numbers(reduced) -> None:
    results, out = reduced
    assert len(results.rows) == 2 * 3 * 2  # shapes x methods x splits
    for row in results.rows:
        assert row["seed"] == 3
        for metric in ("vel_rmse_rollout", "dir_err_rollout", "dtw", "sea"):
            assert np.isfinite(row[metric]) and row[metric] >= 0.0
        assert np.isfinite(row["vel_rmse_field"]) == (row["method"] == "gmr_ds")
    for shape in ("PShape", "Spoon"):  # shapes where the learned DS stays stable (it diverges on many)
        speed = np.sqrt(np.mean([np.sum(d.vel**2, axis=1).mean() for d in load_shape(LASA, shape)]))
        (row,) = [r for r in results.rows if r["shape"] == shape and r["method"] == "learned_ds"
                  and r["split"] == "train"]  # fmt: skip
        assert row["vel_rmse_rollout"] < 0.75 * speed  # standing still would score 1.0 * speed
    assert {p.name for p in results.files.values()} == {"lasa_shapes.csv", "lasa_overall.csv", "lasa.md"}
    assert "SEDS (published) | train | 26 | 3.58" in (out / "lasa.md").read_text()


@needs_lasa
def test_same_seed_same_numbers(reduced) -> None:
    results, _ = reduced
    again = run_lasa_benchmark(LASA, None, shapes=["Spoon"], methods=["learned_ds"], seed=3)
    first = [r for r in results.rows if r["shape"] == "Spoon" and r["method"] == "learned_ds"]
    np.testing.assert_array_equal(  # NaN-aware exact equality; the pool (workers=2) and in-process agree
        [[r[m] for m in METRICS] for r in again.rows], [[r[m] for m in METRICS] for r in first]
    )
    assert [r["n_components"] for r in again.rows] == [r["n_components"] for r in first]


@needs_lasa
def test_cli_helper_writes_tables(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = Namespace(
        data=str(LASA), out=str(tmp_path), shapes="Spoon", methods="learned_ds", workers=1, seed=0
    )
    assert main_lasa(args) == 0
    assert "learned DS, GMM on [xi, xi., xi..] (5.4)" in capsys.readouterr().out
    with pytest.raises(InvalidInput, match="methods"):
        run_lasa_benchmark(LASA, None, shapes=["Spoon"], methods=["seds"])


# ------------------------------------------------------------------------------------------------ methods
def synthetic_demos(n: int = 7, T: int = 200) -> list[LasaDemo]:
    """Spirals into the origin [mm] at slightly different speeds, as LasaDemo records."""
    demos = []
    for k in range(n):
        dt = 0.01 * (1 + 0.05 * k)
        t = np.arange(T) * dt
        s = np.linspace(0.0, 1.0, T)
        pos = 100 * (1 - s)[:, None] * np.column_stack([np.cos(4 * s + 0.1 * k), np.sin(4 * s + 0.1 * k)])
        vel = np.vstack([np.diff(pos, axis=0) / dt, np.zeros((1, 2))])
        demos.append(LasaDemo(t, pos, vel, np.vstack([np.diff(vel, axis=0) / dt, np.zeros((1, 2))]), dt))
    return demos


def test_gmr_ds_evaluates_the_packages_model_as_the_package_does() -> None:
    gmr = pytest.importorskip("gmr")
    demos = synthetic_demos()
    fitted = FITTERS["gmr_ds"](demos[:4], 0)
    X = np.concatenate([np.column_stack([d.pos, d.vel]) for d in demos[:4]])
    model = gmr.GMM(n_components=GMR_DS_COMPONENTS, random_state=0).from_samples(X, init_params="kmeans++")
    x = np.concatenate([d.pos for d in demos])
    expected = model.predict(np.array([0, 1]), x)
    np.testing.assert_allclose(fitted.field(x), expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("method", ["gmr_vite", "learned_ds", "gmr_ds"])
def test_reproductions_rolled_together_equal_those_rolled_alone(method: str) -> None:
    if method == "gmr_ds":
        pytest.importorskip("gmr")
    demos = synthetic_demos()
    fitted = FITTERS[method](demos[:4], 0)
    together = fitted.rollout(demos, 300, 1e3)
    for n, demo in enumerate(demos):
        alone = fitted.rollout([demo], 300, 1e3)
        for a, b in zip(together, alone, strict=True):
            np.testing.assert_allclose(a[n], b[0], rtol=0, atol=1e-9)


def test_a_reproduction_leaving_the_bound_is_held() -> None:
    def step(x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return 2.0 * x, x  # doubles every step

    positions, velocities, diverged = roll_together(step, np.array([[1.0, 0.0], [0.001, 0.0]]), 10, 100.0)
    assert diverged.tolist() == [True, False]
    np.testing.assert_array_equal(positions[0, 7:], [[64.0, 0.0]] * 4)  # 128 > 100: held at 64 from step 7
    np.testing.assert_array_equal(velocities[0, 7:], 0.0)
    np.testing.assert_allclose(positions[1, -1], [1.024, 0.0])
    held, _, out = held_outside(positions[1], velocities[1], 0.5)
    assert out and held[8, 0] == pytest.approx(0.256)  # 0.512 > 0.5 at step 9: held at step 8's 0.256
    np.testing.assert_array_equal(held[9:], [held[8]] * 2)
