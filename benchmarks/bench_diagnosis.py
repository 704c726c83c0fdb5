"""Benchmark (not a test): the diagnosis's confusion matrix, error rates and speed on generated cases.

The cases are tests/diagnosis_cases.py's (``make_cases``): exact reference truths (no FE code) of
four rotors unlike each other, each hidden effect in the reference's own terms at two strengths
("near" and "above" the detection limit, stated there and found by
benchmarks/find_detection_limits.py), pairs, a spurious frequency (no shape rows) with a
mechanism, geometry errors (the truth built from a changed drawing, the diagnosis given the
nominal one), effects outside the library (right answer ``unexplained``) and clean data.
Noise: frequencies 0.3 % (std_hz given), shapes at 9 stations 2 % (amplitude_std given).

Each case runs ``diagnose(rotor, measured, shapes=case.shapes, heldout=False,
noise_model="measured")`` (``--heldout``: True; ``--noise-model budget``: the package's default,
the error budget's total as every fit's sigma). The cases state their noise exactly (std_hz is the
noise drawn), so ``measured`` is this matrix's default: it measures the search and the decision,
and keeps the figures comparable with those before the budget. Printed: the confusion matrix (rows: the true cause(s), ``consistent`` for clean data;
columns: the named causes, ``consistent`` or ``unexplained``), the top-cause hit rate on "above"
(target >= 90 %) and on "near" cases, the truth among causes or alternatives, wrong material
causes on geometry-error cases (a material cause named in ``causes`` while no geometry cause is
in causes or alternatives; target 0), false alarms on clean cases, the magnitude errors per
truth form (cases whose top causes are right), and the time per diagnosis (median, max; targets
<= 1 s and <= 3 s) against one base fit of the same rotor on the same mesh (target: median
<= 30 x), with the load average (figures under load are not final).

Run: ``PYTHONPATH=src python benchmarks/bench_diagnosis.py [--quick] [--workers N] [--heldout]
[--rotors ...] [--seeds 1 2] [--no-shapes] [--noise-model measured|budget] [--all-cases]``.
"""

from __future__ import annotations

import argparse
import collections
import math
import os
import statistics
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import diagnosis_cases as dc  # noqa: E402

from rotor_id.discrepancy.diagnose import diagnose  # noqa: E402
from rotor_id.fit import fit_rotor  # noqa: E402
from rotor_id.parallel import map_cases  # noqa: E402

MATERIAL = {"shaft_modulus", "core_shear", "core_mass"}
GEOMETRY = {"shaft_diameter_left", "shaft_diameter_right", "core_position", "core_length", "ring_mass"}
HIT_TARGET, MEDIAN_TARGET_S, SLOWEST_TARGET_S, RATIO_TARGET = 0.90, 1.0, 3.0, 30.0


@dataclass(frozen=True)
class Outcome:
    """What one diagnosis said about one case (plain data, back from a worker)."""

    case: str
    verdict: str
    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    closest: str | None
    estimates: dict[str, float]
    excluded_modes: tuple[int, ...]
    seconds: float
    error: str | None = None


def run_case(item: tuple[dc.DiagnosisCase, bool, str]) -> Outcome:
    """Diagnose one case (module level: shipped to a worker by reference)."""
    case, heldout, noise_model = item
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    try:
        d = diagnose(dc.rotor(case.rotor), case.measured, "branched", shapes=case.shapes, heldout=heldout,
                     noise_model=noise_model)
    except Exception as err:  # a benchmark records a failing case and goes on
        return Outcome(case.name, "error", (), (), None, {}, (), time.perf_counter() - t0, f"{type(err).__name__}: {err}")
    closest = getattr(d, "closest", None)
    return Outcome(case.name, d.verdict, tuple(d.causes), tuple(d.alternatives),
                   closest if closest is None or isinstance(closest, str) else "+".join(closest),
                   {k: float(v) for k, v in d.estimates.items()}, tuple(d.excluded_modes), time.perf_counter() - t0)


def base_fit_seconds(name: str, *, per_mode: bool, repeats: int = 3) -> float:
    """Median time of one base fit (fit_rotor, branched, the diagnosis's mesh, a clean case's data with shapes).

    ``per_mode=False``: the fit alone; ``True``: with the per-mode one-parameter values (fit_rotor's
    default, as the diagnosis's own base fit)."""
    rot = dc.rotor(name)
    model = dc.diagnosis_model(rot)
    modes, shapes = dc.truth_data(rot, dc.truth(rot), seed=7)
    fit_rotor(model, modes, shapes, per_mode=per_mode, noise_model="measured")  # warm-up (CasADi function creation)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fit_rotor(model, modes, shapes, per_mode=per_mode, noise_model="measured")
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# -------------------------------------------------------------- judging
def truth_label(case: dc.DiagnosisCase) -> str:
    """The true cause set, sorted (the matrix compares sets, as the hit rates do)."""
    return "+".join(sorted(case.causes)) if case.causes else "consistent"


def named_label(o: Outcome) -> str:
    if o.error:
        return "error"
    return "+".join(sorted(o.causes)) if o.verdict == "discrepancy" else "consistent"


def top_hit(case: dc.DiagnosisCase, o: Outcome) -> bool:
    """The named causes are the truth's (as a set; clean: consistent; spurious: the right label set aside)."""
    if o.error:
        return False
    if not case.causes:
        return o.verdict == "consistent"
    ok = o.verdict == "discrepancy" and set(o.causes) == set(case.causes)
    if ok and case.spurious_label is not None:
        ok = o.excluded_modes == (case.spurious_label,)
    return ok


def truth_listed(case: dc.DiagnosisCase, o: Outcome) -> bool:
    """The truth is the top cause(s) or one of the alternatives."""
    return top_hit(case, o) or (o.verdict == "discrepancy" and bool(case.causes)
                                and any(set(a.split("+")) == set(case.causes) for a in o.alternatives))


def wrong_material(o: Outcome) -> bool:
    """A material cause named while no geometry cause is among the causes or alternatives."""
    offered = set(o.causes) | {p for a in o.alternatives for p in a.split("+")}
    return bool(MATERIAL & set(o.causes)) and not (GEOMETRY & offered)


def magnitude_error(param: str, estimate: float, true: float) -> tuple[float, str]:
    """(error, unit): decades for Kr, circular distance for the lost zone's centre, absolute for a, else relative."""
    if param == "Kr":
        return abs(math.log10(estimate / true)), "dec"
    if param == "contact_lost_centre":
        d = abs(estimate - true) % 1.0
        return min(d, 1.0 - d), "abs"
    if param == "contact_profile_a" or true == 0.0:
        return abs(estimate - true), "abs"
    return abs(estimate / true - 1.0), "rel"


# ------------------------------------------------------------- printing
def print_confusion(cases, outcomes) -> None:
    rows: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for c, o in zip(cases, outcomes):
        rows[truth_label(c)][named_label(o)] += 1
    cols = sorted({k for r in rows.values() for k in r}, key=lambda k: (-sum(r[k] for r in rows.values()), k))
    code = {k: f"C{i + 1}" for i, k in enumerate(cols)}
    width = max(len(r) for r in rows) + 2
    print("\nconfusion matrix (rows: the truth; columns: the named causes; counts):")
    print(" " * width + "".join(f"{code[k]:>4s}" for k in cols) + "     n  right")
    for r in sorted(rows):
        n = sum(rows[r].values())
        print(f"{r:{width}s}" + "".join(f"{rows[r][k] or '.':>4}" for k in cols) + f"  {n:4d}  {rows[r][r] / n:5.0%}")
    print("  columns: " + "; ".join(f"{code[k]} = {k}" for k in cols))


def rate(flags) -> str:
    flags = list(flags)
    return f"{sum(flags)}/{len(flags)} = {sum(flags) / len(flags):.0%}" if flags else "n/a (no cases)"


def print_rates(cases, outcomes) -> None:
    pairs = list(zip(cases, outcomes))
    print("\ntop-cause hit rate (the named causes are the truth's; clean: consistent):")
    for mag in ("above", "near"):
        sel = [(c, o) for c, o in pairs if c.magnitude == mag]
        print(f"  {mag:5s}: {rate(top_hit(c, o) for c, o in sel)}" + ("  (target >= 90 %)" if mag == "above" else ""))
        for cat in dc.CATEGORIES:
            sub = [(c, o) for c, o in sel if c.category == cat]
            if sub:
                print(f"         {cat:20s} {rate(top_hit(c, o) for c, o in sub)}")
    named = [(c, o) for c, o in pairs if c.causes]
    print(f"truth among causes or alternatives (all but clean): {rate(truth_listed(c, o) for c, o in named)}")
    for mag in ("above", "near"):
        print(f"  {mag:5s}: {rate(truth_listed(c, o) for c, o in named if c.magnitude == mag)}")
    geo = [(c, o) for c, o in pairs if c.category == "geometry"]
    bad = [(c, o) for c, o in geo if wrong_material(o)]
    print(f"wrong material causes on geometry-error cases: {len(bad)}/{len(geo)} (target 0)")
    for c, o in bad:
        print(f"    {c.name}: named {'+'.join(o.causes)}, alternatives {list(o.alternatives)}")
    clean = [(c, o) for c, o in pairs if c.category == "clean"]
    print(f"false alarms on clean cases: {rate(o.verdict != 'consistent' for c, o in clean)}")
    spur = [(c, o) for c, o in pairs if c.spurious_label is not None]
    print(f"spurious frequency set aside with the right label: "
          f"{rate(c.spurious_label in o.excluded_modes for c, o in spur)}")
    outside = [(c, o) for c, o in pairs if c.category == "outside"]
    if outside:
        print("outside the library (right answer unexplained): closest named:")
        for c, o in outside:
            print(f"    {c.name}: {named_label(o)} (closest {o.closest})")


def print_magnitudes(cases, outcomes) -> None:
    errors: dict[tuple[str, str], list[float]] = collections.defaultdict(list)
    units: dict[tuple[str, str], str] = {}
    for c, o in zip(cases, outcomes):
        if not top_hit(c, o) or not c.truth_values:
            continue
        form = "+".join(n for n, _ in c.forms)
        for p, true in c.truth_values.items():
            if p in o.estimates:
                e, u = magnitude_error(p, o.estimates[p], true)
                errors[(form, p)].append(e)
                units[(form, p)] = u
    print("\nmagnitude errors (cases with the right top causes; rel = relative, dec = decades, abs = absolute):")
    for (form, p), errs in sorted(errors.items()):
        u = units[(form, p)]
        fmt = (lambda e: f"{e:7.1%}") if u == "rel" else (lambda e: f"{e:7.3f}")
        print(f"  {form:34s} {p:32s} n={len(errs):3d}  median {fmt(statistics.median(errs))}  max {fmt(max(errs))}"
              f"{'' if u == 'rel' else ' ' + u}")
    mappings = {"+".join(n for n, _ in c.forms): c.mapping for c in cases if c.truth_values}
    print("  truth values in the candidates' terms: " + " | ".join(f"{k}: {v}" for k, v in sorted(mappings.items())
                                                                    if "+" not in k))


def print_times(cases, outcomes, rotors) -> None:
    load = os.getloadavg()
    print(f"\ntime per diagnosis (s; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, not final under load):")
    all_t = [o.seconds for o in outcomes if not o.error]
    for name in rotors:
        ts = [o.seconds for c, o in zip(cases, outcomes) if c.rotor == name and not o.error]
        if not ts:
            continue
        base, base_pm = base_fit_seconds(name, per_mode=False), base_fit_seconds(name, per_mode=True)
        med = statistics.median(ts)
        print(f"  {name:8s} n={len(ts):3d}  median {med:6.2f}  max {max(ts):6.2f}  one base fit {base:6.3f} "
              f"(with per-mode values {base_pm:6.3f})  median / base fit {med / base:6.1f}x ({med / base_pm:5.1f}x)")
    if all_t:
        print(f"  all      n={len(all_t):3d}  median {statistics.median(all_t):6.2f} (target <= {MEDIAN_TARGET_S:g})  "
              f"max {max(all_t):6.2f} (target <= {SLOWEST_TARGET_S:g}); ratio target <= {RATIO_TARGET:g}x a base fit")
    print("  (a diagnosis's time includes building its models; a base fit's is fit_rotor alone on a built model, "
          "with shapes, after one warm-up; the ratio is to the fit without per-mode values, in brackets with them)")


# ----------------------------------------------------------------- main
def quick_subset(cases: list, rotors) -> list:
    """Each single form once "above" and once "near" (on rotors taken in turn), each pair and spurious
    case once (rotors in turn), the first clean case of each rotor: every category, form and rotor."""
    forms, seen_clean, out = list(dc.FORMS), set(), []
    for c in cases:
        names = tuple(n for n, _ in c.forms)
        if c.category == "clean":
            keep = c.rotor not in seen_clean
            seen_clean.add(c.rotor)
        elif c.category == "pair":
            keep = dc.PAIRS.index(names) % len(rotors) == rotors.index(c.rotor)
        elif c.category == "spurious+mechanism":
            keep = (len(dc.PAIRS) + dc.SPURIOUS_WITH.index(names[0])) % len(rotors) == rotors.index(c.rotor)
        else:
            keep = (forms.index(names[0]) + (c.magnitude == "near")) % len(rotors) == rotors.index(c.rotor)
        if keep:
            out.append(c)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", nargs="+", default=list(dc.DEFAULT_ROTORS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[1])
    ap.add_argument("--clean", type=int, default=2, help="clean cases per rotor and seed")
    ap.add_argument("--quick", action="store_true", help="a subset: each form once above and once near")
    ap.add_argument("--heldout", action="store_true", help="diagnose with heldout=True")
    ap.add_argument("--no-shapes", action="store_true", help="frequencies only")
    ap.add_argument("--noise-model", choices=("measured", "budget"), default="measured",
                    help="every fit's sigma: the cases' stated std_hz (default) or the error budget's total")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--all-cases", action="store_true", help="print one line per case (default: the misses)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    cases = dc.make_cases(rotors=args.rotors, seeds=args.seeds, shapes=not args.no_shapes, n_clean=args.clean)
    if args.quick:
        cases = quick_subset(cases, args.rotors)
    load0, t0 = os.getloadavg()[0], time.perf_counter()
    outcomes = map_cases(run_case, [(c, args.heldout, args.noise_model) for c in cases], workers=args.workers)
    wall = time.perf_counter() - t0
    print(f"diagnosis benchmark: {len(cases)} cases, rotors {' '.join(args.rotors)}, seeds {args.seeds}"
          f"{' (quick subset)' if args.quick else ''}; {dc.N_MODES} modes, noise {dc.NOISE:.1%} of f"
          + ("" if args.no_shapes else f", shapes at {dc.N_STATIONS} stations {dc.SHAPE_NOISE:.0%}")
          + f"; heldout={args.heldout}; noise model {args.noise_model}; {wall:.0f} s wall, workers {args.workers or 1}, load at start {load0:.2f}")
    print("cases per category: " + ", ".join(f"{k} {v}" for k, v in collections.Counter(c.category for c in cases).items()))
    capped = [f"{r}/{f} ({why})" for r, forms in dc.CAPPED.items() if r in args.rotors for f, why in forms.items()]
    print("'above' capped at the form's max_strength: " + ("; ".join(capped) or "none"))
    for c, o in zip(cases, outcomes):
        if args.all_cases or not top_hit(c, o):
            print(f"  {'ok  ' if top_hit(c, o) else 'MISS'} {c.name:52s} truth {truth_label(c):34s} named {named_label(o):30s}"
                  f" alt {list(o.alternatives)} closest {o.closest} excl {list(o.excluded_modes)} {o.seconds:5.1f}s"
                  + (f" {o.error}" if o.error else ""))
    print_confusion(cases, outcomes)
    print_rates(cases, outcomes)
    print_magnitudes(cases, outcomes)
    print_times(cases, outcomes, args.rotors)


if __name__ == "__main__":
    main()
