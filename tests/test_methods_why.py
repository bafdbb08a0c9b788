"""methods-60's "explained by" cells come from the settings' named differences, none left blank."""

from studio.lab.exp_methods import _comparisons
from studio.lab.settings import SETTINGS


def _stats() -> dict:
    values = {"nac": (2900.0, 300.0, 400.0, 763.0, 1164.0, 30.1, 21.2),
              "taguchi": (1798.0, 58.0, 47.0, 1362.0, 1198.0, 50.2, 34.1),
              "cmaes": (2998.0, 15.0, 5.0, 2100.0, 900.0, 38.3, 31.5)}  # fmt: skip
    return {(n, m): v for n in SETTINGS for m, v in values.items()}


def test_every_row_is_explained_by_a_named_difference() -> None:
    converged = {"thesis": [1761] * 38 + [1816] * 22, "ours": [1761] * 60}
    rows = _comparisons(_stats(), False, converged)
    assert all(row.why for row in rows if row.agrees is not True)
    why = {row.quantity: row.why for row in rows}
    assert why["Taguchi trials to R_t, mean (std)"].startswith("tau (35.0 against 70.0), the only setting")
    assert (
        "38 of 60 in the thesis settings (the others 1816)"
        in why["Taguchi trials to convergence, mean (std)"]
    )
    assert "nac (ours: exploration parameter, max_episodes 30)" in why["NAC trials to R_t, mean (std)"]
    assert "|r|" not in why["NAC final fitness, mean (std)"].replace("\\|r\\|", "")  # escaped in the table
