"""The quick chapter-3 experiments reproduce the thesis's qualitative results and write their files."""

import argparse
import csv

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.lab.ch3_jobs import smallest_sufficient_gamma, y_switch
from studio.lab.experiments import EXPERIMENTS, main_experiment, register, run_experiments
from studio.lab.report import write_report

CHAPTER_3 = ["reaching-dot", "stirring", "cost-maps"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("lab")
    write_report(out, run_experiments(CHAPTER_3, out, quick=True, workers=2, seed=1))
    return out


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_files_are_written(report):
    text = (report / "report.md").read_text()
    for name in ("reaching-dot", "stirring", "cost-maps"):
        folder = report / name
        assert list(folder.glob("*.csv")) and list(folder.glob("*.png")), name
        assert all(p.stat().st_size > 1000 for p in folder.glob("*.png"))
    assert "| Quantity | Thesis | Ours | Agrees |" in text  # reaching-dot, cost-maps
    assert "| Thesis settings here | Our settings here |" in text  # stirring
    assert text.count("**Agreement.**") == 3 and "reaching-dot/reaching_H_gamma.png" in text


def test_ipsilateral_substitution_with_the_dot_and_not_without(report):
    everything = _rows(report / "reaching-dot" / "reaching.csv")
    assert {r["setting"] for r in everything} == {"thesis", "ours"}
    chosen = {(r["setting"], r["robot"], r["dot"]): r["arm"] for r in everything if r["chosen"] == "True"}
    gamma = {(r["setting"], r["robot"], r["dot"], r["arm"]): float(r["gamma_star"]) for r in everything}
    for setting in ("thesis", "ours"):  # on the dots teacher's reaches from the body's middle
        for robot in ("hoap2", "hoap3"):
            assert chosen[(setting, robot, "True")] == "left"  # with the dot: the other arm, ipsilaterally
            assert chosen[(setting, robot, "False")] == "right"  # without it the gesture is copied ...
            assert gamma[(setting, robot, "False", "right")] < 0.5  # ... by following the joint angles
    assert len({r["seed"] for r in everything if r["robot"] == "hoap3"}) == 1  # seed recorded per job


def test_gamma_star_near_zero_at_location_a_in_both_settings(report):
    """(B's interior minimum in the thesis setting is tested on 6 demonstrations in test_gamma_settings.)"""
    rows = {(r["setting"], r["robot"], r["location"]): r for r in _rows(report / "stirring" / "stirring.csv")}
    for setting in ("thesis", "ours"):
        for robot in ("hoap2", "hoap3"):
            assert float(rows[(setting, robot, "A")]["gamma_star"]) < 0.25


def test_sugar_switches_arm_near_the_symmetry_axis(report):
    rows = _rows(report / "cost-maps" / "cost_maps.csv")
    switch = _rows(report / "cost-maps" / "switch.csv")
    for robot in ("hoap2", "hoap3"):
        sugar = [r for r in rows if r["robot"] == robot and r["task"] == "sugar"]
        ys = sorted({float(r["y"]) for r in sugar})
        extent = ys[-1] - ys[0]
        assert {r["arm"] for r in sugar if float(r["y"]) == ys[0]} == {"right"}
        # The far edge is left by most rows; its corner nearest the body can tie (H 0.63 both ways, seen on
        # hoap3 with the quick teacher demonstrations).
        far = [r["arm"] for r in sugar if float(r["y"]) == ys[-1]]
        assert far.count("left") >= 2 / 3 * len(far), far
        y = [float(s["y_switch"]) for s in switch if s["robot"] == robot and s["task"] == "sugar"]
        assert np.all(np.isfinite(y)) and abs(np.mean(y)) < 0.1 * extent


def test_helpers_read_flat_curves_and_switches():
    assert smallest_sufficient_gamma([(0.0, 0.05), (0.5, 0.04), (1.0, 0.2)]) == 0.0
    assert smallest_sufficient_gamma([(0.0, 0.5), (0.5, 0.04), (1.0, 0.2)]) == 0.5
    assert y_switch([-1.0, 0.0, 1.0], [0.1, 0.3, 0.5], [0.5, 0.2, 0.1]) == pytest.approx(-0.2)
    assert y_switch([0.0, 1.0], [0.1, 0.1], [0.2, 0.2]) is None


def test_registry_rejects_unknown_and_duplicate_names(tmp_path):
    assert {"reaching-dot", "stirring", "cost-maps"} <= set(EXPERIMENTS)
    with pytest.raises(InvalidInput, match="experiment must be one of"):
        run_experiments(["nope"], tmp_path)
    with pytest.raises(InvalidInput, match="taken"):
        register("stirring", "again", EXPERIMENTS["stirring"].run)


def test_the_cli_entry_writes_one_section(tmp_path):
    args = argparse.Namespace(
        name="stirring", quick=True, workers=1, out=str(tmp_path), scheduler=None, seed=1
    )
    assert main_experiment(args) == 0
    text = (tmp_path / "stirring.md").read_text()
    assert "| Thesis settings here | Our settings here |" in text and "gamma* at A" in text
