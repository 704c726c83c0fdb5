"""Benchmark (not a test): two hidden causes at once, found by pair.

The seven two-cause cases of issue 17 item 5, each a truth of the exact reference solver
(:mod:`rotor_id.reference`, no FE code) with both effects written in the reference's own terms
(tests/diagnosis_cases.py ``FORMS``: :mod:`rotor_id.reference.mechanisms`, never a candidate's
modifier), each effect at its "above" strength on that rotor (tests/diagnosis_cases.py
``STRENGTHS``), a spurious peak inserted between modes 2 and 3 where the pair has one (no shape
rows). Noise: frequencies 0.3 % of f (given as ``std_hz``), shapes at 9 stations 2 % of the largest
amplitude (given as ``amplitude_std``; ``--no-shapes``: frequencies only); ``--noise-model``
``measured`` (every fit's sigma the file's std_hz, the exact noise of these data) or ``budget``
(the package's default: the error budget's total, larger than the data's noise; on code whose
``diagnose`` has no ``noise_model`` the budget is computed and passed as ``std_hz``, as
``rotor-id diagnose`` did then).

A case is **found** when the named causes are the pair's (as a set; a spurious peak also with the
right label set aside; an end mass named without its side, ``end_mass``, counts for either side);
**listed** when the pair is the named causes or one of the alternatives. Printed: one line per case,
then per pair found / listed / named one cause of it only, and the time per diagnosis.

Run: ``PYTHONPATH=src python benchmarks/bench_pairs.py [--rotors 225IIP 560IIP] [--seeds 1 2 3]
[--noise-model measured|budget] [--no-shapes] [--workers N]``.
"""

from __future__ import annotations

import argparse
import collections
import inspect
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
from rotor_id.parallel import map_cases  # noqa: E402

#: The issue's seven pairs: (label, truth forms, spurious peak, expected causes).
PAIR_CASES = (
    ("end mass + spurious peak", ("end_body_left",), True, ("end_mass_left", "spurious_mode")),
    ("core mass + shaft modulus", ("core_mass", "shaft_modulus"), False, ("core_mass", "shaft_modulus")),
    ("contact loss + end mass", ("loose_middle", "end_body_right"), False, ("contact_profile", "end_mass_right")),
    ("core shear + spurious peak", ("core_shear",), True, ("core_shear", "spurious_mode")),
    ("core shear + core mass", ("core_shear", "core_mass"), False, ("core_mass", "core_shear")),
    ("core mass + one loose end", ("core_mass", "loose_left_end"), False, ("contact_profile", "core_mass")),
    ("shaft modulus + end mass", ("shaft_modulus", "end_body_right"), False, ("end_mass_right", "shaft_modulus")),
)
SPURIOUS_AFTER = 2


@dataclass(frozen=True)
class PairCase:
    label: str
    rotor: str
    seed: int
    expected: tuple[str, ...]
    spurious_label: int | None
    measured: object
    shapes: object


@dataclass(frozen=True)
class Outcome:
    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    excluded: tuple[int, ...]
    sides: dict
    seconds: float
    error: str | None = None


def make_case(rotor: str, label: str, forms: tuple[str, ...], spurious: bool, expected: tuple[str, ...],
              seed: int, shapes: bool) -> PairCase:
    rot = dc.rotor(rotor)
    effects = tuple((f, dc.STRENGTHS[rotor][f][2]) for f in forms)  # each at its "above" strength
    case_seed = dc._case_seed(rot, "pair:" + label, "above", seed)
    measured, sh = dc.truth_data(rot, dc.truth(rot, effects), seed=case_seed, shapes=shapes)
    spur = None
    if spurious:
        measured, spur = dc.with_spurious(measured, SPURIOUS_AFTER, case_seed)
        sh = None if sh is None else dc.with_spurious_shapes(sh, spur)
    return PairCase(label, rotor, seed, expected, spur, measured, sh)


def run_case(item: tuple[PairCase, str]) -> Outcome:
    case, noise_model = item
    warnings.simplefilter("ignore")
    kwargs, measured = {}, case.measured
    t0 = time.perf_counter()
    try:
        if "noise_model" in inspect.signature(diagnose).parameters:
            kwargs["noise_model"] = noise_model
        elif noise_model == "budget":  # a diagnose before its noise_model: the budget as `rotor-id diagnose` passed it
            from rotor_id.fit.budgeted import fit_rotor, with_sigma
            from rotor_id.models import build_model

            budget = fit_rotor(build_model(dc.rotor(case.rotor), "branched"), measured, case.shapes,
                               per_mode=False).error_budget
            measured = with_sigma(measured, budget.total_hz)
        d = diagnose(dc.rotor(case.rotor), measured, "branched", shapes=case.shapes, heldout=False, **kwargs)
    except Exception as err:  # a benchmark records a failing case and goes on
        return Outcome((), (), (), {}, time.perf_counter() - t0, f"{type(err).__name__}: {err}")
    return Outcome(tuple(d.causes), tuple(d.alternatives), tuple(d.excluded_modes), dict(getattr(d, "sides", {})),
                   time.perf_counter() - t0)


def _matches(named: tuple[str, ...] | set, expected: tuple[str, ...]) -> bool:
    sideless = {e: e.rsplit("_", 1)[0] for e in expected if e.startswith("end_mass_")}
    want = {sideless.get(e, e) for e in expected}
    got = {c.rsplit("_", 1)[0] if c.startswith("end_mass_") else c for c in named}
    return got == want if sideless else set(named) == set(expected)


def found(case: PairCase, o: Outcome) -> bool:
    if o.error or not _matches(o.causes, case.expected):
        return False
    return case.spurious_label is None or o.excluded == (case.spurious_label,)


def listed(case: PairCase, o: Outcome) -> bool:
    return found(case, o) or any(_matches(tuple(a.split("+")), case.expected) for a in o.alternatives)


def one_only(case: PairCase, o: Outcome) -> bool:
    return not o.error and len(o.causes) == 1 and _matches((o.causes[0],), (o.causes[0],)) and any(
        _matches((o.causes[0],), (e,)) for e in case.expected)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", nargs="+", default=["225IIP", "560IIP"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--noise-model", choices=("measured", "budget"), default="measured")
    ap.add_argument("--no-shapes", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    cases = [make_case(r, label, forms, spur, expected, seed, not args.no_shapes)
             for label, forms, spur, expected in PAIR_CASES for r in args.rotors for seed in args.seeds]
    load0, t0 = os.getloadavg()[0], time.perf_counter()
    outcomes = map_cases(run_case, [(c, args.noise_model) for c in cases], workers=args.workers)
    wall = time.perf_counter() - t0
    print(f"pairs benchmark: {len(cases)} cases ({len(PAIR_CASES)} pairs x rotors {' '.join(args.rotors)} x seeds "
          f"{args.seeds}); {dc.N_MODES} modes (+1 spurious peak where stated), frequency noise {dc.NOISE:.1%} of f"
          + (" (frequencies only)" if args.no_shapes else f", shapes at {dc.N_STATIONS} stations {dc.SHAPE_NOISE:.0%}")
          + f"; noise model {args.noise_model}; heldout=False; {wall:.0f} s wall, load at start {load0:.2f}")
    for c, o in zip(cases, outcomes):
        mark = "ok  " if found(c, o) else ("alt " if listed(c, o) else "MISS")
        print(f"  {mark} {c.label:28s} {c.rotor:7s} seed {c.seed}  named {'+'.join(o.causes) or 'consistent':40s} "
              f"excl {list(o.excluded)} alt {list(o.alternatives)[:3]} {o.seconds:5.1f}s" + (f" {o.error}" if o.error else ""))
    print(f"\n{'pair':30s} {'found':>7s} {'listed':>7s} {'one only':>9s}   (found: named both; listed: named or an "
          "alternative; one only: one of the two named alone)")
    per = collections.defaultdict(list)
    for c, o in zip(cases, outcomes):
        per[c.label].append((c, o))
    total = [0, 0, 0, 0]
    for label, *_ in PAIR_CASES:
        rows = per[label]
        f, l, one = (sum(fn(c, o) for c, o in rows) for fn in (found, listed, one_only))
        total = [total[0] + f, total[1] + l, total[2] + one, total[3] + len(rows)]
        print(f"{label:30s} {f:3d}/{len(rows):<3d} {l:3d}/{len(rows):<3d} {one:4d}/{len(rows):<3d}")
    print(f"{'all':30s} {total[0]:3d}/{total[3]:<3d} {total[1]:3d}/{total[3]:<3d} {total[2]:4d}/{total[3]:<3d}")
    times = [o.seconds for o in outcomes if not o.error]
    load = os.getloadavg()
    print(f"time per diagnosis: median {statistics.median(times):.2f} s, max {max(times):.2f} s "
          f"(load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f})")


if __name__ == "__main__":
    main()
