"""The two settings of the experiments name every difference (issue 14: nothing hides in a default)."""

import pytest

from studio.exceptions import InvalidInput
from studio.lab.report import Comparison, comparison_table, settings_table
from studio.lab.settings import OURS, THESIS, WHY, differences, setting
from studio.learn.ik import OURS_IK, THESIS_IK


def test_every_difference_is_named_with_its_reason() -> None:
    rows = differences()
    named = {row[0] for row in rows}
    assert {"nac", "nac_convergence", "tau", "chess_space", "learned_spring", "gamma_ik", "cmaes"} == named
    assert all(row[1] != row[2] and row[3] == WHY[row[0]] for row in rows)
    assert "taguchi" not in named  # Taguchi runs as the thesis's in both
    assert rows[-1][:2] == ("cmaes", "(not in the thesis)")  # its stopping rule is named too


def test_the_thesis_setting_is_as_written() -> None:
    assert THESIS.nac["exploration"] == "action" and "max_episodes" not in THESIS.nac  # (4.12), angle test
    assert THESIS.tau == 35.0 and THESIS.chess_space == "joint" and THESIS.learned_spring == 0.0
    assert THESIS.gamma_ik == THESIS_IK and OURS.gamma_ik == OURS_IK
    assert OURS.nac["exploration"] == "parameter" and OURS.nac["max_episodes"] == 30
    assert setting("thesis") is THESIS
    with pytest.raises(InvalidInput) as error:
        setting("mine")
    assert error.value.field == "setting"


def test_the_tables_show_thesis_thesis_settings_and_ours() -> None:
    rows = [Comparison("q", "1716", "300", False, "1800", "tau"), Comparison("r", "x", "y", None)]
    table = comparison_table(rows)
    assert table.splitlines()[0].startswith(
        "| Quantity | Thesis | Thesis settings here | Our settings here |"
    )
    assert "| q | 1716 | 1800 | 300 | no | tau |" in table
    assert "| Setting | Thesis | Ours | Why ours differs |" in settings_table(differences())
    assert comparison_table([Comparison("q", "a", "b", True)]).startswith("| Quantity | Thesis | Ours |")
