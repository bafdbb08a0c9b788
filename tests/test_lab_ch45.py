"""The quick chapter 4-5 and cross-embodiment experiments reproduce the thesis's qualitative results."""

import csv

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.lab import ch45_jobs, exp_ch5, exp_ch45, exp_chess, exp_embodiment, exp_learned_ds, exp_methods
from studio.lab.report import write_section
from studio.tasks import box

RUNS = {
    "nac-starts": exp_ch45.run_nac_starts,
    "methods-60": exp_methods.run_methods,
    "chess": exp_chess.run_chess,
    "potential-field": exp_ch5.run_potential_field,
    "learned-repulsor": exp_ch5.run_learned_repulsor,
    "learned-ds": exp_learned_ds.run_learned_ds,
    "embodiment": exp_embodiment.run_embodiment,
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("lab45")
    sections = {name: run(out, True, 2, None, 1) for name, run in RUNS.items()}
    for s in sections.values():
        write_section(out, s)
    return out, sections


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_files_and_sections_are_written(report):
    out, sections = report
    for name, s in sections.items():
        folder = out / name
        assert list(folder.glob("*.csv")) and list(folder.glob("*.png")), name
        assert all(p.stat().st_size > 1000 for p in folder.glob("*.png"))
        text = (out / f"{name}.md").read_text()
        assert "| Quantity | Thesis |" in text and "**Agreement.**" in text
        assert s.quick and s.seed == 1 and s.wall_s > 0 and s.comparisons


def test_no_rl_needed_for_the_highest_start(report):
    out, _ = report
    rows = _rows(out / "nac-starts" / "nac_runs.csv")
    top = [
        r
        for r in rows
        if r["start"] == "23" and (r["version"], r["stopping"]) in {("1", "distance"), ("2", "threshold")}
    ]
    assert len(top) == 8 and all(r["trials"] == "1" and r["first_success"] == "True" for r in top)
    low = [
        int(r["trials"])
        for r in rows
        if r["start"] == "1"
        and r["version"] == "1"
        and r["stopping"] == "distance"
        and r["setting"] == "ours"
    ]
    assert min(low) > 1  # the lowest start is blocked: eNAC has to learn (fig. 4.14)
    assert len({r["seed"] for r in rows}) == len(rows)  # every run records its own seed


def test_taguchi_final_fitness_spreads_less_than_nac_in_both_settings(report):
    out, sections = report
    rows = _rows(out / "methods-60" / "methods_summary.csv")
    for setting in ("thesis", "ours"):
        summary = {r["method"]: r for r in rows if r["setting"] == setting}
        assert float(summary["taguchi"]["fitness_std"]) < float(summary["nac"]["fitness_std"])
        assert summary["taguchi"]["runs"] == "3" and summary["nac"]["runs"] == "6"  # Taguchi: deterministic
    thesis_nac = {r["method"]: r for r in rows if r["setting"] == "thesis"}["nac"]
    ours_nac = {r["method"]: r for r in rows if r["setting"] == "ours"}["nac"]
    # (4.12) exploration needs more trials to R_t than our parameter-space exploration
    assert float(thesis_nac["to_threshold_mean"]) > float(ours_nac["to_threshold_mean"])
    text = (out / "methods-60.md").read_text()
    assert "| Thesis settings here | Our settings here |" in text


def test_the_repulsor_lowers_mean_fitness_over_the_starts(report):
    out, _ = report
    rows = _rows(out / "potential-field" / "potential_field.csv")
    with_r = np.mean([float(r["fitness_with"]) for r in rows])
    without = np.mean([float(r["fitness_without"]) for r in rows])
    assert with_r < without
    assert sum(r["success_with"] == "True" for r in rows) > sum(r["success_without"] == "True" for r in rows)


def test_learned_repulsor_and_learned_ds_improve_the_fitness(report):
    out, _ = report
    for r in _rows(out / "learned-repulsor" / "learned_repulsor.csv"):
        assert float(r["fitness_learned"]) <= float(r["fitness_default"])
    row = next(r for r in _rows(out / "learned-ds" / "learned_ds.csv") if r["setting"] == "ours")
    assert row["collided_first"] == "True" and float(row["fitness_final"]) < float(row["fitness_first"])
    assert abs(float(row["learned_time"]) - float(row["vite_time"])) < 0.5 * float(row["vite_time"])


def test_embodiment_trades_the_gesture_for_the_cup(report):
    out, _ = report
    rows = _rows(out / "embodiment" / "embodiment.csv")
    for robot in ("hoap3", "hoap2"):
        mine = {(r["alpha_joints"], r["alpha_object"]): r for r in rows if r["imitator"] == robot}
        assert len(mine) == 6  # the simplex grid of step 1/2
        gesture, cup = mine[("1", "0")], mine[("0", "1")]
        assert float(gesture["H_joints"]) < 0.05 < float(cup["H_joints"])
        assert float(cup["cup_error"]) < float(gesture["cup_error"])


def test_the_same_seed_gives_the_same_run():
    model = exp_ch45.fitted_model("box", 1)
    start = box.start_line(ch45_jobs.ROBOT, ch45_jobs.ARM, 23)[11].tolist()
    a = ch45_jobs.nac_start_job(model, start, 2, "distance", 40, 7)
    b = ch45_jobs.nac_start_job(model, start, 2, "distance", 40, 7)
    assert a == b


def test_bad_input_is_rejected():
    assert exp_embodiment.simplex_grid(0.5)[0] == (0.0, 0.0, 1.0)
    assert all(sum(a) == pytest.approx(1.0) for a in exp_embodiment.simplex_grid(0.1))
    with pytest.raises(InvalidInput, match="count"):
        ch45_jobs.workspace_starts(0)
    model = exp_ch45.fitted_model("box", 1)
    start = box.start_line(ch45_jobs.ROBOT, ch45_jobs.ARM, 3)[2].tolist()
    with pytest.raises(InvalidInput, match="stopping"):
        ch45_jobs.nac_start_job(model, start, 2, "patience", 10, 0)
