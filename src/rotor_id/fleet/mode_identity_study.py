"""Which mode is mode 3? The pairing hypotheses of each paper rotor, by two tests that fail differently.

For each rotor and each hypothesis of :data:`HYPOTHESES` (which model mode each measured mode is, ``0`` for a
measured mode that is no bending mode of the beam model: a suspension, non-bending or other-plane mode):

- **the ratio test** (:func:`.mode_identity.pairing_tests`): consecutive frequency ratios, scale-free, over the
  core parameter and the reconstruction's geometry prior (the fleet's surrogate of the ``stepped`` nominal,
  :func:`.geometry.paper_geometry`), with the measurement's relative uncertainty alone and with a model error
  ``sigma_model`` per frequency (the fleet calibration's); a p-value (chi-square, used modes - 2 dof);
- **the diagnosis** (:func:`rotor_id.discrepancy.diagnose`, public API only): the base model fitted on the
  same nominal rotor with the measured modes labelled by the hypothesis (label k pairs with model mode k; a
  set-aside mode dropped), no mechanism, no held-out folds: its noise test's p-value and chi-square. Between
  hypotheses on the same measured modes the chi-square difference is a likelihood ratio
  ``exp(-delta chi2 / 2)`` (same parameters, same data). And the diagnosis's own spurious-mode search
  (``candidates=(SPURIOUS,)``, so ``allow_spurious``): which measured mode, if any, it sets aside.

The two fail differently: the diagnosis sees the nominal geometry exactly (a frequency above the ceiling
rejects every pairing), the ratio test forgives any overall scale and the prior's geometry. The paper's
Fig. 10 (355IIP(A) only) states that the three measured shapes match the model's first three at the minimum
error, for all three models; it prints no MAC, so it enters as that statement (:data:`FIG10`), not a number.

``python -m rotor_id.fleet.mode_identity_study`` prints the tables (a few minutes on one core).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..discrepancy import SPURIOUS, diagnose
from ..fit.noise import standard_uncertainty_hz
from ..io import load_modes
from ..measured import MeasuredModes
from ..paper.tables import modes_table3_path, paper_rotor_names
from ..parallel import map_cases
from .calibration import calibrate_fleet
from .geometry import paper_geometry
from .mode_identity import pairing_tests
from .table import build_table

__all__ = ["HYPOTHESES", "FIG10", "Hypothesis", "RotorIdentity", "rotor_identity", "mode_identity_study", "identity_markdown",
           "fleet_sigma_model"]  # fmt: skip

#: (what the hypothesis says, pairing per number of measured modes: model mode per measured mode, 0 = set aside).
HYPOTHESES: tuple[tuple[str, dict[int, tuple[int, ...]]], ...] = (
    ("by order", {3: (1, 2, 3), 4: (1, 2, 3, 4)}),
    ("a model mode unseen below measured 3 (e.g. the core on its layer)", {3: (1, 2, 4), 4: (1, 2, 4, 5)}),
    ("a model mode unseen between measured 3 and 4", {4: (1, 2, 3, 5)}),
    ("measured 3 no beam bending mode (suspension, non-bending, other plane)", {3: (1, 2, 0), 4: (1, 2, 0, 3)}),
    ("measured 4 no beam bending mode", {4: (1, 2, 3, 0)}),
    ("a model mode below measured 1 (the core on its layer)", {3: (2, 3, 4), 4: (2, 3, 4, 5)}),
)
#: The paper's Fig. 10 text (Section 4.1): rotor -> what it says about the shapes.
FIG10 = {"355IIP(A)": "Fig. 10: the three measured shapes match the model's first three at the minimum error (all three "
                      "models; no MAC printed): supports by order"}  # fmt: skip
#: Model modes the surrogate carries (the highest pairing names 5).
N_MODEL_MODES = 5


@dataclass(frozen=True)
class Hypothesis:
    """One pairing hypothesis on one rotor.

    Attributes
    ----------
    label: what it says; pairing: model mode (1-based) per measured mode, 0 = set aside.
    ratio_p, ratio_p_model_error: the ratio test's p-value, geometry and noise only / with ``sigma_model``
        (NaN when fewer than three modes are paired: not testable by ratios).
    ratio_d2, ratio_dof: its statistic and degrees of freedom (geometry and noise only).
    diag_chi2, diag_dof, diag_p: the diagnosis's base fit under this labelling: chi-square, dof, noise-test p.
    diag_flags: that fit's status flags (e.g. ``at_bound``), so no number comes without its status.
    """

    label: str
    pairing: tuple[int, ...]
    ratio_p: float
    ratio_p_model_error: float
    ratio_d2: float
    ratio_dof: int
    diag_chi2: float
    diag_dof: int
    diag_p: float
    diag_flags: tuple[str, ...]


@dataclass(frozen=True)
class RotorIdentity:
    """The hypotheses of one rotor, and what the diagnosis's spurious-mode search chose.

    Attributes
    ----------
    rotor, model: names; sigma_model: the model error the ratio test's second p-value allows (relative).
    measured_hz: the measured frequencies.
    hypotheses: in :data:`HYPOTHESES` order (those defined for this many measured modes).
    spurious_verdict, spurious_causes: the diagnosis with ``candidates=(SPURIOUS,)``: its verdict and causes
        (``("unexplained",)`` when even the best set-aside mode leaves the residuals beyond the noise);
    spurious_key, spurious_excluded, spurious_p: its chosen candidate (the closest one when unexplained): name,
        the measured labels it sets aside, its noise-test p-value.
    fig10: the paper's Fig. 10 statement for this rotor, ``""`` if none.
    """

    rotor: str
    model: str
    sigma_model: float
    measured_hz: tuple[float, ...]
    hypotheses: tuple[Hypothesis, ...]
    spurious_verdict: str
    spurious_causes: tuple[str, ...]
    spurious_key: str
    spurious_excluded: tuple[int, ...]
    spurious_p: float
    fig10: str = ""

    def by_order(self) -> Hypothesis:
        return self.hypotheses[0]


def _relabelled(measured: MeasuredModes, pairing: tuple[int, ...]) -> MeasuredModes:
    """The measured modes a hypothesis keeps, labelled by the model mode each pairs with."""
    keep = [j for j, k in enumerate(pairing) if k > 0]
    std = None if measured.std_hz is None else np.asarray(measured.std_hz)[keep]
    return MeasuredModes(measured.rotor, tuple(pairing[j] for j in keep), np.asarray(measured.frequencies_hz)[keep], std,
                         source=measured.source)  # fmt: skip


def rotor_identity(name: str, model: str = "branched", *, sigma_model: float, measured: MeasuredModes | None = None) -> RotorIdentity:
    """Every hypothesis of :data:`HYPOTHESES` on paper rotor ``name`` under ``model`` (module docstring)."""
    measured = load_modes(modes_table3_path(), rotor=name)[name] if measured is None else measured
    geometry = paper_geometry(name)
    f = np.asarray(measured.frequencies_hz, dtype=float)
    rel = standard_uncertainty_hz(f, measured.std_hz) / f
    table = build_table(geometry, model, N_MODEL_MODES)
    rows = []
    for label, by_count in HYPOTHESES:
        pairing = by_count.get(f.size)
        if pairing is None:
            continue
        if sum(k > 0 for k in pairing) >= 3:
            strict = pairing_tests(table, f, relative_std=rel, pairings=[pairing])[0]
            loose = pairing_tests(table, f, relative_std=rel, sigma_model=sigma_model, pairings=[pairing])[0]
            ratio = (strict.p_value, loose.p_value, strict.d2, strict.dof)
        else:
            ratio = (float("nan"), float("nan"), float("nan"), 0)
        d = diagnose(geometry.rotor, _relabelled(measured, pairing), model, candidates=(), heldout=False,
                     noise_model="measured")  # the study's stated 1 % noise, as the ratio test's
        rows.append(Hypothesis(label, pairing, *ratio, d.base.chi2, d.base.dof, d.base.p_value, tuple(sorted(d.base_flags))))
    spur = diagnose(geometry.rotor, measured, model, candidates=(SPURIOUS,), heldout=False, noise_model="measured")
    return RotorIdentity(name, model, sigma_model, tuple(float(x) for x in f), tuple(rows), spur.verdict, tuple(spur.causes),
                         spur.chosen.key, tuple(int(x) for x in spur.chosen.excluded_modes), float(spur.chosen.p_value),
                         FIG10.get(name, ""))  # fmt: skip


def _identity_case(args) -> RotorIdentity:
    name, model, sigma_model = args
    return rotor_identity(name, model, sigma_model=sigma_model)


def fleet_sigma_model(model: str, rotors: Sequence[str]) -> float:
    """The fleet calibration's posterior mean model error (relative) of ``model`` on the paper ``rotors`` (no folds)."""
    measured = load_modes(modes_table3_path())
    cal = calibrate_fleet([paper_geometry(n) for n in rotors], [measured[n] for n in rotors], model, leave_one_out=False, baselines=False)
    return float(cal.population["sigma_model"]["mean"])


def mode_identity_study(model: str = "branched", *, rotors: Sequence[str] | None = None, sigma_model: float | None = None,
                        executor=None, workers: int | None = None) -> tuple[RotorIdentity, ...]:  # fmt: skip
    """:func:`rotor_identity` on each paper rotor (default all nine); ``sigma_model`` default: :func:`fleet_sigma_model`."""
    names = tuple(paper_rotor_names() if rotors is None else rotors)
    sm = fleet_sigma_model(model, names) if sigma_model is None else float(sigma_model)
    return tuple(map_cases(_identity_case, [(n, model, sm) for n in names], executor=executor, workers=workers))


def _lr(delta_chi2: float) -> str:
    """exp(-delta / 2), as a power of ten when tiny."""
    log10 = -0.5 * delta_chi2 / np.log(10.0)
    return f"{10**log10:.2g}" if log10 > -3 else f"1e{log10:.0f}"


def _p(x: float) -> str:
    return "-" if x != x else f"{x:.2g}" if x >= 1e-3 else f"{x:.0e}"


def identity_markdown(study: Sequence[RotorIdentity]) -> str:
    """Markdown: per rotor a table of its hypotheses, then one line per rotor on what the two tests say."""
    sm = study[0].sigma_model
    lines = [f"Which mode is mode 3 ({study[0].model} model)? Per rotor and pairing hypothesis (model mode per measured mode, "
             f"0 = set aside): the ratio test's p-value with the measurement's 1 % and the reconstruction's geometry prior, "
             f"then with a model error of {sm * 100:.1f} % per frequency (the fleet calibration's); the diagnosis's base fit "
             f"under that labelling on the nominal reconstruction: chi-square/dof, noise-test p, and the likelihood ratio "
             f"exp(-delta chi2 / 2) against pairing by order where the hypothesis keeps the same modes.", ""]  # fmt: skip
    for r in study:
        order = r.by_order()
        lines += [f"**{r.rotor}** (measured {', '.join(f'{x:.0f}' for x in r.measured_hz)} Hz)"
                  + (f"; {r.fig10}" if r.fig10 else ""), "",
                  "| hypothesis | pairing | ratio p (geometry) | ratio p (+ model error) | diagnosis chi2/dof | diagnosis p | LR vs by order | fit flags |",
                  "|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for h in r.hypotheses:
            same = all(k > 0 for k in h.pairing) and all(k > 0 for k in order.pairing)
            lr = "1" if h is order else (_lr(h.diag_chi2 - order.diag_chi2) if same else "- (other modes)")
            lines.append(f"| {h.label} | {h.pairing} | {_p(h.ratio_p)} | {_p(h.ratio_p_model_error)} | {h.diag_chi2:.1f}/{h.diag_dof} | "
                         f"{_p(h.diag_p)} | {lr} | {', '.join(h.diag_flags) or 'none'} |")  # fmt: skip
        spur = ", ".join(map(str, r.spurious_excluded)) or "none"
        lines += ["", f"Diagnosis with the spurious-mode hypothesis allowed: {r.spurious_verdict} ({', '.join(r.spurious_causes) or 'no cause'}); "
                      f"its {'closest ' if r.spurious_causes == ('unexplained',) else ''}candidate {r.spurious_key} sets aside measured "
                      f"mode(s) {spur}, noise-test p {_p(r.spurious_p)}.", ""]  # fmt: skip
    lines.append(identity_summary(study))
    return "\n".join(lines) + "\n"


def identity_summary(study: Sequence[RotorIdentity], alpha: float = 0.01) -> str:
    """One paragraph from the numbers: where by-order pairing is rejected, and which alternative fares best."""
    rej = [r.rotor for r in study if r.by_order().ratio_p < alpha]
    rej_me = [r.rotor for r in study if r.by_order().ratio_p_model_error < alpha]
    better = []
    for r in study:
        testable = [h for h in r.hypotheses[1:] if h.ratio_p == h.ratio_p]
        best = max(testable, key=lambda h: h.ratio_p, default=None)
        if best is not None and best.ratio_p > r.by_order().ratio_p:
            better.append(f"{r.rotor}: {best.pairing} p {_p(best.ratio_p)} vs {_p(r.by_order().ratio_p)}")
    set_aside = [f"{r.rotor} ({', '.join(map(str, r.spurious_excluded))})" for r in study
                 if r.spurious_excluded and r.spurious_causes != ("unexplained",)]
    closest = [f"{r.rotor} ({', '.join(map(str, r.spurious_excluded))})" for r in study
               if r.spurious_excluded and r.spurious_causes == ("unexplained",)]
    return (f"Pairing by order rejected by the ratio test at p < {alpha} on {len(rej)} of {len(study)} rotors with geometry and "
            f"noise only ({', '.join(rej) or 'none'}), on {len(rej_me)} with the model error ({', '.join(rej_me) or 'none'}). "
            f"An alternative with a larger ratio-test p-value than by order: {'; '.join(better) or 'none'}. "
            f"The diagnosis's spurious-mode search set aside a measured mode and passed the noise test on {len(set_aside)} of "
            f"{len(study)} rotors{': ' + ', '.join(set_aside) if set_aside else ''}; its closest candidate set one aside without "
            f"passing on {len(closest)}{': ' + ', '.join(closest) if closest else ''}.")  # fmt: skip


if __name__ == "__main__":  # pragma: no cover - the documented way to print the tables
    print(identity_markdown(mode_identity_study()))
