"""Benchmark (not a test): speed and error rates of :func:`rotor_id.discrepancy.diagnose` on generated cases.

The cases are those of ``tests/test_discrepancy.py`` (its truth builders are imported from there):
each hidden mechanism in a representation other than the candidate's, and a spurious frequency
inserted between modes 2 and 3, for several rotors and seeds, plus clean data (truth = the base
model on a 4x finer mesh). Every diagnosis runs with ``heldout=True`` (the time per rotor includes
the leave-one-mode-out fits).

Printed: time per diagnosis per rotor (median/max; target < 5 s), hit rate (the truth is the top
cause), hit-or-alternative rate, false-alarm rate (clean data not consistent) and the magnitude
error of the estimated mechanism parameter (relative; in decades for Kr; for contact_profile
against the step's L2 projection a = 0.8; for the spurious mode: the excluded label and Kc).

Run: ``python benchmarks/bench_diagnosis.py [--rotors 225IIP 400IIP 560IIP] [--seeds 1 2] [--clean-seeds 8]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

from rotor_id.discrepancy.diagnose import diagnose

_spec = importlib.util.spec_from_file_location("_cases", Path(__file__).resolve().parents[1] / "tests" / "test_discrepancy.py")
cases = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cases)

CONTACT_A_PROJECTION = 0.8


def truth_value(mechanism: str, rot) -> float:
    return {"core_mass": cases.CORE_MASS_FACTOR, "shaft_modulus": cases.SHAFT_E_FACTOR,
            "end_mass_left": cases.END_MASS_FRACTION * rot.total_mass_kg, "core_shear": cases.CORE_SHEAR_FACTOR,
            "contact_profile": CONTACT_A_PROJECTION, "interface_rotation": cases.KR_TRUE}[mechanism]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", nargs="+", default=["225IIP", "400IIP", "560IIP"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--clean-seeds", type=int, default=6)
    args = ap.parse_args()
    warnings.simplefilter("ignore")

    times: dict[str, list[float]] = {r: [] for r in args.rotors}
    hits = alts = n_mech = 0
    errors: dict[str, list[float]] = {}
    misses: list[str] = []
    spurious_ok = n_spurious = 0
    kc_err: list[float] = []
    alarms = n_clean = 0

    def run(name, data):
        t0 = time.perf_counter()
        d = diagnose(cases.rotor(name), data, heldout=True)
        times[name].append(time.perf_counter() - t0)
        return d

    for name in args.rotors:
        rot = cases.rotor(name)
        for mech in cases.MECHANISMS:
            for seed in args.seeds:
                d = run(name, cases.measured(name, mech, seed))
                n_mech += 1
                top = d.causes == (mech,)
                alt = top or (d.verdict == "discrepancy" and mech in d.alternatives)
                hits += top
                alts += alt
                if not alt:
                    misses.append(f"{name}/{mech}/seed {seed}: {d.verdict} {'+'.join(d.causes)}")
                    continue
                fit = next(c for c in d.candidates if c.causes == (mech,))
                est, true = fit.estimates[cases.EXTENSION_PARAMETER[mech]], truth_value(mech, rot)
                err = abs(np.log10(est / true)) if mech == "interface_rotation" else abs(est / true - 1.0)
                errors.setdefault(mech, []).append(err)
        for seed in args.seeds:
            data, label = cases.with_spurious(cases.measured(name, None, seed), after=2, seed=seed)
            d = run(name, data)
            n_spurious += 1
            ok = "spurious_mode" in d.causes and d.excluded_modes == (label,)
            spurious_ok += ok
            if ok:
                kc_err.append(abs(d.estimates["Kc"] / cases.KC_TRUE - 1.0))
            else:
                misses.append(f"{name}/spurious/seed {seed}: {d.verdict} {'+'.join(d.causes)} excluded {d.excluded_modes}")
        for seed in range(1000, 1000 + args.clean_seeds):
            d = run(name, cases.measured(name, None, seed))
            n_clean += 1
            alarms += d.verdict != "consistent"

    print(f"diagnose benchmark: rotors {' '.join(args.rotors)}, seeds {args.seeds}, {args.clean_seeds} clean seeds per rotor, "
          f"{cases.N_MODES} modes, noise {cases.NOISE:.1%}, heldout=True")
    print("time per diagnosis (s), all cases / target < 5 s:")
    for name, ts in times.items():
        print(f"  {name:8s} n={len(ts):3d}  median {statistics.median(ts):6.2f}  max {max(ts):6.2f}")
    print(f"hidden mechanisms: {n_mech} cases; hit (top cause) {hits / n_mech:.1%}; hit or alternative {alts / n_mech:.1%}")
    print(f"spurious frequency: {spurious_ok}/{n_spurious} set aside with the right label; "
          f"Kc error median {statistics.median(kc_err):.1%} max {max(kc_err):.1%}" if kc_err else "spurious: none found")
    print(f"false alarms (clean data not consistent): {alarms}/{n_clean} = {alarms / max(n_clean, 1):.1%}")
    print("magnitude error of the mechanism's parameter (relative; Kr in decades; contact_profile vs a = 0.8):")
    for mech, errs in errors.items():
        unit = " dec" if mech == "interface_rotation" else ""
        fmt = (lambda e: f"{e:.3f}{unit}") if unit else (lambda e: f"{e:.1%}")
        print(f"  {mech:20s} n={len(errs):2d}  median {fmt(statistics.median(errs))}  max {fmt(max(errs))}")
    for m in misses:
        print(f"  missed: {m}")


if __name__ == "__main__":
    main()
