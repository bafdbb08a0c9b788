"""The two settings every experiment runs where they differ: the thesis's, as written (with our errata only),
and ours, each difference named.

:data:`THESIS` takes the thesis's success test, exploration, stopping rules, spaces and IK; where the thesis
leaves a value open (eNAC's windows, alpha of 3.30) it says so in :data:`WHY`. :data:`OURS` is what the
studio uses and what we believe works better on our simulated arm. :func:`differences` lists every field
where the two differ, with the reason; the report prints it, so nothing we changed hides in a default.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

from studio.arm.reaching import TAU
from studio.arm.rollout import LEARNED_ATTRACT
from studio.exceptions import InvalidInput
from studio.learn.ik import OURS_IK, THESIS_IK, GammaIK


def _frozen(values: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(values))


@dataclass(frozen=True)
class Setting:
    """One setting of the experiments.

    Attributes
    ----------
    name : {"thesis", "ours"}
    nac : mapping
        eNAC's settings (:func:`~studio.learn.improve.nac.run_nac`) on the box task.
    nac_convergence : mapping
        The reward-slope test (4.34) of eNAC's convergence runs.
    taguchi : mapping
        Taguchi's settings (:func:`~studio.learn.improve.taguchi.run_taguchi`).
    tau : float
        tau of gamma v2 (4.5-4.8).
    chess_space : {"joint", "cartesian"}
        Where the chess task's DS runs (A.1).
    learned_spring : float
        Spring to the goal [1/s^2] added to the learned DS (5.6-5.10).
    gamma_ik : GammaIK
        The gamma-balance IK (3.30)-(3.33) of the chapter-3 experiments.
    """

    name: str
    nac: Mapping[str, Any]
    nac_convergence: Mapping[str, Any]
    taguchi: Mapping[str, Any]
    tau: float
    chess_space: str
    learned_spring: float
    gamma_ik: GammaIK


THESIS = Setting(
    name="thesis",
    nac=_frozen(
        {"exploration": "action", "window": 5, "angle_tolerance": 5.0, "per_component": 5, "batch": 5}
    ),
    nac_convergence=_frozen({"convergence_window": 10, "slope_tolerance": 0.1}),
    taguchi=_frozen({"array": "L54", "reduction": 0.8, "tolerance": 0.05, "range_tolerance": 1e-3}),
    tau=35.0,
    chess_space="joint",
    learned_spring=0.0,
    gamma_ik=THESIS_IK,
)
"""The thesis as written: eNAC explores the noisy profile of (4.12), one regression per mu_k (4.5.3), updates
when w is steady (angle test) only; Taguchi on L54 to complete convergence; gamma v2 with tau 35; chess in
joint space (A.1); the learned DS of (5.6)-(5.10) alone; (3.30) open loop."""

OURS = Setting(
    name="ours",
    nac=_frozen({"exploration": "parameter", "max_episodes": 30}),
    nac_convergence=_frozen({"convergence_window": 5, "slope_tolerance": 0.5}),
    taguchi=_frozen({"array": "L54", "reduction": 0.8, "tolerance": 0.05, "range_tolerance": 1e-3}),
    tau=TAU,
    chess_space="cartesian",
    learned_spring=LEARNED_ATTRACT,
    gamma_ik=OURS_IK,
)
"""The studio's: see :data:`WHY` for each difference from :data:`THESIS`."""

SETTINGS: Mapping[str, Setting] = MappingProxyType({"thesis": THESIS, "ours": OURS})

WHY: Mapping[str, str] = MappingProxyType(
    {
        "nac": "ours explores in parameter space (sigma 5 % of the range) and forces an update every 30 "
        "episodes: with (4.12) and the angle test alone eNAC rarely updates on the arm within 400 episodes",
        "nac_convergence": "the thesis gives no window h_r or epsilon_r for (4.34); ours (5, 0.5) is loose "
        "and stops early, the thesis setting here uses (10, 0.1)",
        "tau": "with tau 35 the mean profile of few demonstrations carries the hand into the box's wall "
        "before the DS takes over; 70 (inside the thesis's [35, 170]) hands over sooner",
        "chess_space": "the hand-space DS avoids V more directly; A.1 uses the chapter-4 joint-space system",
        "learned_spring": "without a spring the learned DS's rest point is not the goal (ends 4-5 cm off)",
        "gamma_ik": "20 % feedback of the hand's error and a rest-posture pull (alpha 0.1; the thesis gives "
        "no alpha) keep the hand on the path, but make a hump in H(gamma) and push the stirring minima to "
        "the ends",
        "cmaes": "CMA-ES is not in the thesis; in both settings it converges as the thesis's Taguchi does "
        "(F and the range tolerance of Taguchi's settings), since pycma's own tolfun and tolx (1e-11) do not "
        "stop it within 3000 trials; methods-60 runs it 10 times per start, as eNAC (mostly to its budget)",
    }
)
"""Why ours differs from the thesis, per field of :class:`Setting` and per addition of :data:`ADDED`."""

ADDED: Mapping[str, str] = MappingProxyType(
    {
        "cmaes": "stops when its best fitness per generation is steady within F and sigma max_i sqrt(C_ii) "
        "/ sigma0 < range_tolerance (Taguchi's 0.05 and 1e-3)"
    }
)
"""What both settings use that the thesis does not have, listed with the differences."""


def setting(name: str) -> Setting:
    """The setting called ``name`` ("thesis" or "ours"), or :class:`InvalidInput`."""
    if name not in SETTINGS:
        raise InvalidInput(f"setting: {name!r}, expected one of {tuple(SETTINGS)}", field="setting")
    return SETTINGS[name]


def differences() -> list[tuple[str, str, str, str]]:
    """(field, thesis value, our value, why) for every field where :data:`THESIS` and :data:`OURS` differ,
    then for each of :data:`ADDED`."""
    rows = []
    for f in fields(Setting):
        if f.name == "name":
            continue
        a, b = getattr(THESIS, f.name), getattr(OURS, f.name)
        if a != b:
            rows.append((f.name, _show(a), _show(b), WHY[f.name]))
    return rows + [(name, "(not in the thesis)", ours, WHY[name]) for name, ours in ADDED.items()]


def _show(value: Any) -> str:
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {v}" for k, v in value.items())
    if isinstance(value, GammaIK):
        return f"feedback {value.feedback}, alpha {value.null_gain}"
    return str(value)
