"""Hit rate against strength (0.5x-10x the detection limit) and false alarms under the correct and misspecified nulls.

Truths: the exact reference (tests/diagnosis_cases.py: branched core, Kc = 3e10 N/m, each hidden
mechanism in the reference's own terms, :mod:`rotor_id.reference.mechanisms`), 4 frequencies with
noise 0.3 % f (stated as ``std_hz``) and, by default, shapes at 9 stations with noise 0.02 (stated
as ``amplitude_std``). Every case is diagnosed as ``rotor-id diagnose`` does by default
(:mod:`rotor_id.cli.diagnose`): the error budget at the base fit (``rotor_id.fit.budgeted``) as
every fit's sigma, then :func:`rotor_id.discrepancy.diagnose` with every candidate. The held-out
folds are skipped: they do not enter the verdict or the causes (``diagnose`` computes them after
the selection), only the reported held-out errors.

**Detection limit** (:mod:`rotor_id.discrepancy.statistics`): per rotor and mechanism the strength
``s50`` at which the noise test has 50 % power, ``lambda(s50) = detection_noncentrality(dof)``,
with ``lambda(s)`` the base fit's chi-square on the noise-free truth data, sigma the budget of the
noise-free clean truth (held fixed along ``s``). "power (theory)" is
``noise_test_power(lambda(k s50), dof)``; "flagged" the measured share of seeds whose verdict is
``discrepancy``; "named" the share whose causes contain the expected mechanism.

**False alarms** on clean truths (share of seeds not ``consistent``), under:

- ``correct``: the truth is the model's form, the noise as stated;
- ``cowper_truth``: the truth's shear coefficients by Cowper (1966), the model's by Hutchinson (2001);
- ``geometry_in_tol``: the rotor file carries :data:`TOLERANCES` as its ``[uncertainty]`` table and the
  truth's drawing is drawn from it (each path normal with its stated sd, per seed);
- ``estimated_sigma``: the shapes without ``amplitude_std`` (the diagnosis estimates it);
- ``std_half``: ``std_hz`` stated as half the real scatter (0.15 % f stated, 0.3 % f real).

Run: ``PYTHONPATH=src nice -n 10 python benchmarks/bench_detection_power.py --quick`` (one rotor,
5 strengths, 4 seeds per point, 10 per null); without ``--quick``: two rotors, 8 strengths, 20 and
40 seeds. Measured on 2 cores loaded 10 deep: ``--quick --seeds 3 --null-seeds 6`` took 614 s for
three mechanisms and the five nulls (a case is 2-8 s: the budget's fit, then the diagnosis), so the
quick defaults take about 20 minutes there; ``--forms`` and ``--nulls`` choose a part.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
import zlib
from dataclasses import dataclass
from typing import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import diagnosis_cases as dc  # noqa: E402

from rotor_id.discrepancy import diagnose  # noqa: E402
from rotor_id.errors import InputError  # noqa: E402
from rotor_id.discrepancy.statistics import (detection_noncentrality, detection_strength,  # noqa: E402
                                             noise_test_power)
from rotor_id.fit.budgeted import fit_rotor, with_sigma  # noqa: E402
from rotor_id.models import build_model  # noqa: E402
from rotor_id.reference import from_rotor  # noqa: E402
from rotor_id.value_paths import get_value, replace_value  # noqa: E402

#: Truth form -> the mechanism's name in the tables (expected cause: tests/diagnosis_cases.py FORMS).
MECHANISMS = {"end_body_left": "end mass", "core_mass": "core mass", "loose_middle": "contact loss",
              "core_shear": "core shear", "shaft_modulus": "shaft modulus"}
MULTIPLES_QUICK = (0.5, 1.0, 2.0, 5.0, 10.0)
MULTIPLES_FULL = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0)
NULLS = ("correct", "cowper_truth", "geometry_in_tol", "estimated_sigma", "std_half")


def tolerances(rot) -> dict[str, float]:
    """The ``[uncertainty]`` table of the ``geometry_in_tol`` null (standard uncertainties, SI): every shaft
    segment's outer diameter 0.05 mm (an IT6-IT7 turned diameter read as 1 sigma), the core's
    length 0.5 mm and mass 1 %, each ring's mass 2 %. A choice for this benchmark, stated here."""
    out = {f"shaft.segments.{i + 1}.outer_diameter_m": 0.05e-3 for i in range(len(rot.segments))}
    if rot.core is not None:
        out["core.length_m"] = 0.5e-3
        out["core.mass_kg"] = 0.01 * rot.core.mass_kg
    for side in ("left", "right"):
        try:
            out[f"rings.{side}.mass_kg"] = 0.02 * get_value(rot, f"rings.{side}.mass_kg")
        except InputError:  # no ring on that side
            pass
    return out


def _seed(*parts) -> int:
    return zlib.crc32("/".join(map(str, parts)).encode())


def user_diagnosis(rot, measured, shapes):
    """What ``rotor-id diagnose`` (its defaults, without the held-out errors) decides on these data."""
    budget = fit_rotor(build_model(rot, "branched"), measured, shapes, per_mode=False).error_budget
    return diagnose(rot, with_sigma(measured, budget.total_hz), "branched", shapes=shapes, heldout=False,
                    noise_model="measured")  # the budget's total already set as sigma


@dataclass(frozen=True)
class Limit:
    """A mechanism's detection limit on one rotor: ``s50``, the dof of the noise test, ``reached``."""

    rotor: str
    form: str
    s50: float
    dof: int
    reached: bool
    noncentrality_of: Callable[[float], float]


def detection_limit(rot, form: str, shapes: bool) -> Limit:
    """``s50`` with the budget of the noise-free clean truth as sigma (module docstring)."""
    clean_modes, clean_shapes = dc.truth_data(rot, dc.truth(rot), seed=None, noise=False, shapes=shapes)
    sigma = fit_rotor(build_model(rot, "branched"), clean_modes, clean_shapes, per_mode=False).error_budget.total_hz
    box: dict[str, int] = {}
    seen: dict[float, float] = {}

    def lam(s: float) -> float:
        if s in seen:
            return seen[s]
        modes, sh = dc.truth_data(rot, dc.truth(rot, ((form, s),)), seed=None, noise=False, shapes=shapes)
        d = diagnose(rot, with_sigma(modes, sigma), "branched", shapes=sh, candidates=(), heldout=False,
                     noise_model="measured")
        box["dof"] = int(d.base.dof)
        seen[s] = float(d.base.chi2)
        return seen[s]

    f = dc.FORMS[form]
    lam(0.02 * f.max_strength)
    s50, _, ok = detection_strength(lam, box["dof"], start=0.02 * f.max_strength, max_strength=f.max_strength)
    return Limit(rot.name, form, s50, box["dof"], ok, lam)


def hit_row(rot, lim: Limit, k: float, seeds: int, shapes: bool) -> tuple[float, float, float, dict[str, int]] | None:
    """(theory power, flagged share, named share, what the flagged misses named instead) at ``k x s50``;
    ``None`` where that strength exceeds the truth form's ``max_strength`` (a lost zone longer than the stack)."""
    s = k * lim.s50
    if s > dc.FORMS[lim.form].max_strength:
        return None
    power = noise_test_power(max(lim.noncentrality_of(s), 0.0), lim.dof)
    cause = dc.FORMS[lim.form].cause
    flagged = named = 0
    misses: dict[str, int] = {}
    for i in range(seeds):
        modes, sh = dc.truth_data(rot, dc.truth(rot, ((lim.form, s),)), seed=_seed(rot.name, lim.form, k, i), shapes=shapes)
        d = user_diagnosis(rot, modes, sh)
        flagged += d.verdict == "discrepancy"
        named += cause in d.causes
        if d.verdict == "discrepancy" and cause not in d.causes:
            key = "+".join(d.causes) + (f" (closest {d.closest})" if d.closest else "")
            misses[key] = misses.get(key, 0) + 1
    return power, flagged / seeds, named / seeds, misses


def null_case(rot, null: str, i: int, shapes: bool):
    """(rotor as the diagnosis reads it, measured, shapes) of one clean truth under ``null``."""
    seed = _seed(rot.name, null, i)
    read, ref = rot, dc.truth(rot)
    if null == "cowper_truth":
        ref = from_rotor(rot, "branched", dc.KC_TRUE, shear_formula="cowper")
    elif null == "geometry_in_tol":
        table = tolerances(rot)
        read = dataclasses.replace(rot, uncertainty=tuple(table.items()))
        rng, drawn = np.random.default_rng(seed), rot
        for path, sd in table.items():
            drawn = replace_value(drawn, path, get_value(drawn, path) + sd * rng.standard_normal())
        ref = from_rotor(drawn, "branched", dc.KC_TRUE)
    modes, sh = dc.truth_data(rot, ref, seed=seed, shapes=shapes)
    if null == "estimated_sigma" and sh is not None:
        sh = dataclasses.replace(sh, amplitude_std=None)
    if null == "std_half":
        modes = dataclasses.replace(modes, std_hz=0.5 * modes.std_hz)
    return read, modes, sh


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one rotor, 5 strengths, 4 seeds per point, 10 clean seeds per null")
    ap.add_argument("--rotors", nargs="+")
    ap.add_argument("--seeds", type=int, help="seeds per strength (default 4 quick, 20 full)")
    ap.add_argument("--null-seeds", type=int, help="seeds per null (default 10 quick, 40 full)")
    ap.add_argument("--no-shapes", action="store_true", help="frequencies only")
    ap.add_argument("--forms", nargs="*", default=list(MECHANISMS), choices=list(MECHANISMS), help="mechanisms (none: skip the hit rates)")
    ap.add_argument("--nulls", nargs="*", default=list(NULLS), choices=list(NULLS), help="the false-alarm nulls (none: skip)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rotors = args.rotors or (["225IIP"] if args.quick else ["225IIP", "400IIP"])
    seeds = args.seeds or (4 if args.quick else 20)
    null_seeds = args.null_seeds or (10 if args.quick else 40)
    multiples = MULTIPLES_QUICK if args.quick else MULTIPLES_FULL
    shapes = not args.no_shapes
    t_start = time.perf_counter()
    print(f"# data: {dc.N_MODES} frequencies, noise {dc.NOISE:.1%} f stated as std_hz"
          + (f"; shapes at {dc.N_STATIONS} stations, noise {dc.SHAPE_NOISE} stated" if shapes else "; no shapes")
          + "; sigma = the error budget (CLI default); held-out folds skipped (no effect on the verdict)")
    for name in rotors:
        rot = dc.rotor(name)
        if args.forms:
            print(f"\n## {name}: hit rate against strength (k x s50, s50 = 50 % power of the noise test)")
            print(f"{'mechanism':14s} {'s50':>10s} {'dof':>4s} {'lam50':>6s} " + " ".join(f"{'k=' + format(k, 'g'):>16s}" for k in multiples))
            print(f"{'':14s} {'':>10s} {'':>4s} {'':>6s} " + " ".join(f"{'power/flag/named':>16s}" for _ in multiples))
        for form in args.forms:
            t0 = time.perf_counter()
            lim = detection_limit(rot, form, shapes)
            cells, missed = [], []
            for k in multiples:
                row = hit_row(rot, lim, k, seeds, shapes)
                if row is None:
                    cells.append("> max_strength")
                    continue
                power, flagged, named, misses = row
                cells.append(f"{power:4.2f}/{flagged:4.2f}/{named:4.2f}")
                missed += [f"k={k:g}: {m} x{n}" for m, n in misses.items()]
            print(f"{MECHANISMS[form]:14s} {lim.s50:10.4g} {lim.dof:4d} {detection_noncentrality(lim.dof):6.2f} "
                  + " ".join(f"{c:>16s}" for c in cells)
                  + ("" if lim.reached else "  (s50 not reached: max_strength)")
                  + f"   [{time.perf_counter() - t0:.0f} s, {seeds} seeds]", flush=True)
            if missed:
                print(f"{'':14s} flagged but named otherwise: " + "; ".join(missed), flush=True)
        print(f"\n## {name}: false alarms on clean truths (share not 'consistent'; {null_seeds} seeds; nominal 5 %)")
        print(f"{'null':18s} {'false alarms':>12s} {'named causes (count)':s}")
        for null in args.nulls:
            t0 = time.perf_counter()
            alarms, named = 0, {}
            for i in range(null_seeds):
                read, modes, sh = null_case(rot, null, i, shapes)
                d = user_diagnosis(read, modes, sh)
                if d.verdict != "consistent":
                    alarms += 1
                    key = "+".join(d.causes)
                    named[key] = named.get(key, 0) + 1
            causes = ", ".join(f"{k} {v}" for k, v in sorted(named.items(), key=lambda kv: -kv[1])) or "-"
            print(f"{null:18s} {alarms / null_seeds:12.2f} {causes}   [{time.perf_counter() - t0:.0f} s]", flush=True)
    print(f"\n# total {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
