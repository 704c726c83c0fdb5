"""The paper's nine rotors diagnosed before and after a geometry tolerance table for the reconstruction's free choices.

Three diagnoses per rotor and base model, each with every candidate that can exist on the rotor
and spurious modes (as :mod:`rotor_id.paper.discrepancy_study`), held-out errors off (they do not
change a verdict):

- ``paper``: as the paper study runs it: Table 3 without ``std_hz``, so the default sigma of 1 %
  of each frequency, no error budget;
- ``budget``: as ``rotor-id diagnose`` runs it by default: the error budget at the base fit
  (:mod:`rotor_id.fit.budgeted`; its measurement part the same 1 % default) as every fit's sigma,
  on the bundled rotor file (no ``[uncertainty]`` table: no geometry part);
- ``budget+tolerances``: the same on the bundled file overlaid with the tolerance table of
  :mod:`rotor_id.fleet.paper_tolerances` (the budget's geometry part from it; the diagnosis reads
  the overlaid rotor, so naming rules that use the table see it).

Each :class:`ToleranceRow` also carries the geometry sigma two ways (the table's independent
paths, as the budget uses it, and the free choices propagated with their correlations,
:func:`~rotor_id.fleet.paper_tolerances.choice_changes_hz`) at the base fit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..discrepancy.diagnose import SPURIOUS, diagnose
from ..fit.budgeted import fit_rotor, with_sigma
from ..fit.noise import DEFAULT_RELATIVE_STD
from ..geometry import Rotor
from ..io import load_modes, load_rotor
from ..measured import MeasuredModes
from ..models import build_model
from ..models.extensions import applicable_extensions
from ..paper.tables import modes_table3_path, paper_rotor_names, rotor_file_stem, rotors_dir
from .paper_tolerances import ToleranceTable, choice_changes_hz, paper_tolerance_table, with_tolerances

__all__ = ["SETTINGS", "Verdict", "ToleranceRow", "diagnose_setting", "tolerance_row", "tolerance_study"]

SETTINGS = ("paper", "budget", "budget+tolerances", "budget+choices")


@dataclass(frozen=True)
class Verdict:
    """One diagnosis in short: ``verdict``, ``cause`` (causes "+"-joined in sorted order, ``"none"`` when
    consistent), ``closest`` (the best failing candidate when unexplained), the base fit's noise-test
    ``base_p_value``, the chosen/closest candidate's ``best_p_value``, ``sigma_pct`` the sigma used per mode
    (% of the frequency), ``notes``."""

    verdict: str
    cause: str
    closest: str | None
    base_p_value: float
    best_p_value: float
    sigma_pct: tuple[float, ...]
    notes: tuple[str, ...]


@dataclass(frozen=True)
class ToleranceRow:
    """One rotor and base model: ``verdicts`` per :data:`SETTINGS`; ``geometry_table_pct`` and
    ``geometry_correlated_pct``: the geometry sigma per mode (% of the frequency) from the table's
    independent paths and from the free choices with their correlations, at the ``budget+tolerances``
    base fit; ``table``: the tolerance table used."""

    rotor: str
    base_model: str
    verdicts: dict[str, Verdict]
    geometry_table_pct: tuple[float, ...]
    geometry_correlated_pct: tuple[float, ...]
    table: ToleranceTable


def _label(causes: Sequence[str]) -> str:
    return "+".join(sorted(causes)) if causes else "none"


def diagnose_setting(rotor: Rotor, measured: MeasuredModes, base_model: str, budget: bool,
                     sigma_hz: np.ndarray | None = None):
    """``(Verdict, base fit of the budget or None)`` of one diagnosis (module docstring); ``sigma_hz``
    given: that sigma (Hz per mode) instead of the budget's."""
    fit = None
    data = measured
    if sigma_hz is not None:
        data = with_sigma(measured, sigma_hz)
    elif budget:
        fit = fit_rotor(build_model(rotor, base_model), measured, per_mode=False)
        data = with_sigma(measured, fit.error_budget.total_hz)
    candidates = applicable_extensions(rotor, base_model) + (SPURIOUS,)
    # the sigma is chosen above (the budget's total, the paper's 1 %, or given): the diagnosis takes it as stated
    d = diagnose(rotor, data, base_model, candidates=candidates, heldout=False, noise_model="measured")
    sigma = data.std_hz if budget or sigma_hz is not None else np.where(np.isnan(measured.std_hz), DEFAULT_RELATIVE_STD * measured.frequencies_hz,
                                                      measured.std_hz)
    closest = _label(d.closest.split("+")) if d.closest is not None else None
    v = Verdict(d.verdict, _label(d.causes), closest, float(d.base_p_value), float(d.chosen.p_value),
                tuple(float(x) for x in 100.0 * np.asarray(sigma) / measured.frequencies_hz), tuple(d.notes))
    return v, fit


def tolerance_row(name: str, base_model: str = "branched", measured: MeasuredModes | None = None) -> ToleranceRow:
    """The three diagnoses of paper rotor ``name`` (the bundled file; Table 3 unless ``measured``)."""
    rotor = load_rotor(rotors_dir() / f"{rotor_file_stem(name)}.toml")
    data = measured if measured is not None else load_modes(modes_table3_path())[name]
    table = paper_tolerance_table(name)
    overlaid = with_tolerances(rotor, table)
    verdicts = {"paper": diagnose_setting(rotor, data, base_model, False)[0],
                "budget": diagnose_setting(rotor, data, base_model, True)[0]}
    verdicts["budget+tolerances"], fit = diagnose_setting(overlaid, data, base_model, True)
    _, changes = choice_changes_hz(build_model(rotor, base_model), fit.all_values, fit.pairing.model_modes, name)
    correlated = np.sqrt((changes ** 2).sum(axis=0))
    b = fit.error_budget
    sigma = np.sqrt(b.total_hz ** 2 - b.part("geometry") ** 2 + correlated ** 2)
    verdicts["budget+choices"] = diagnose_setting(overlaid, data, base_model, True, sigma_hz=sigma)[0]
    f = data.frequencies_hz
    return ToleranceRow(name, base_model, verdicts,
                        tuple(float(x) for x in 100.0 * fit.error_budget.part("geometry") / f),
                        tuple(float(x) for x in 100.0 * correlated / f), table)


def tolerance_study(rotors: Sequence[str] | None = None, base_models: Sequence[str] = ("branched",)) -> tuple[ToleranceRow, ...]:
    """:func:`tolerance_row` for each base model and paper rotor (default: the nine of Table 3)."""
    names = [n for n in paper_rotor_names() if rotors is None or n in rotors]
    return tuple(tolerance_row(n, m) for m in base_models for n in names)
