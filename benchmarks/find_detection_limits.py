"""One-off: the detection limits behind tests/diagnosis_cases.py's STRENGTHS (run it, paste the dict).

For each rotor and truth form (tests/diagnosis_cases.py ``FORMS``: each hidden effect in the
reference's own terms, strength ``s``), find ``s`` where the branched base model fitted to the
NOISE-FREE truth data reaches ``chi2 = ratio x chi2.ppf(0.95, dof)`` for the ratios of
``TARGET_RATIOS`` (1: the limit, 1.5: "near", 10: "above"). The fit is ``fit_rotor`` (scipy) on
the diagnosis's mesh (``MESH_REFINEMENT`` = 2 x finer than the default), with the stated noise
as weights: 4 frequencies with std 0.3 % f and shapes at 9 stations with amplitude_std 0.02
(dof 35). The noise-free chi2 is the noncentrality of the noisy data's chi2, so this "limit"
(noncentrality = the 95 % quantile, 49.8 at dof 35) is where the noise test has 99 % power, not 50 %
(:func:`rotor_id.discrepancy.statistics.noise_test_power`); "near" and "above" lie higher still. The
detection limit proper (50 % power, the error budget as sigma) is
:func:`rotor_id.discrepancy.statistics.detection_strength`, measured by benchmarks/bench_detection_power.py;
the STRENGTHS here stay as they are (the diagnosis cases are defined by them).

The search: :func:`rotor_id.discrepancy.statistics.strength_for_noncentrality` (secant steps in
log s vs log chi2, bracketed), converged when chi2 is within 3 % of the target. A form whose chi2
stays below a target up to its ``max_strength`` gets no strength there (None), except "above",
kept at ``max_strength`` when its chi2 reaches ``ABOVE_FLOOR`` x the quantile (listed in CAPPED).

Run: ``PYTHONPATH=src python benchmarks/find_detection_limits.py [--rotors ...] [--forms ...]``.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import scipy.stats

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import diagnosis_cases as dc  # noqa: E402

from rotor_id.discrepancy.statistics import strength_for_noncentrality  # noqa: E402
from rotor_id.fit import fit_rotor  # noqa: E402

#: First probe, as a fraction of each form's max_strength (Kr: an absolute 1e7 N m/rad).
FIRST_PROBE = 0.02
TOLERANCE = 0.03
#: An "above" not reached within max_strength is kept (at max_strength, listed in CAPPED) only if its chi2
#: there is at least this multiple of the quantile; else the form has no "above" case on that rotor.
ABOVE_FLOOR = 5.0


def base_chi2(rot, model, form: str, s: float) -> tuple[float, int]:
    """chi2 and dof of the base fit to the noise-free truth with ``form`` at strength ``s``."""
    modes, shapes = dc.truth_data(rot, dc.truth(rot, ((form, s),)), seed=None, noise=False)
    r = fit_rotor(model, modes, shapes, per_mode=False, noise_model="measured")
    return float(r.chi2), int(r.dof)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", nargs="+", default=list(dc.DEFAULT_ROTORS))
    ap.add_argument("--forms", nargs="+", default=list(dc.FORMS))
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    out: dict[str, dict[str, tuple[float | None, ...]]] = {}
    capped: dict[str, dict[str, str]] = {}
    for name in args.rotors:
        rot, t0 = dc.rotor(name), time.perf_counter()
        model = dc.diagnosis_model(rot)
        out[name] = {}
        for form in args.forms:
            f = dc.FORMS[form]
            if form == "ring_mass" and not rot.rings:
                continue
            points: list = []
            dof_box = []

            def chi2_of(s, form=form):
                c, d = base_chi2(rot, model, form, s)
                dof_box.append(d)
                return c

            start = 1e7 if form == "interface_rotation" else FIRST_PROBE * f.max_strength
            points.append((start, chi2_of(start)))
            q95 = scipy.stats.chi2.ppf(0.95, dof_box[0])
            row = []
            for key, ratio in dc.TARGET_RATIOS.items():
                s, c, ok = strength_for_noncentrality(chi2_of, ratio * q95, start=start, max_strength=f.max_strength,
                                                     rtol=TOLERANCE, points=points)
                if not ok and (key != "above" or c < ABOVE_FLOOR * q95):
                    row.append(None)
                else:
                    row.append(float(f"{s:.4g}"))
                    if not ok:
                        capped.setdefault(name, {})[form] = f"above at max_strength: chi2 = {c / q95:.2f} x q95"
                print(f"{name:8s} {form:24s} {key:6s} s = {s:.4g}  chi2 {c:8.2f} (target {ratio * q95:7.2f}, dof {dof_box[0]})"
                      f"{'' if ok else '  NOT REACHED: max_strength or no convergence'}", flush=True)
            out[name][form] = tuple(row)
        print(f"# {name}: {time.perf_counter() - t0:.0f} s", flush=True)
    print("STRENGTHS = {")
    for name, forms in out.items():
        print(f"    {name!r}: {{")
        for form, row in forms.items():
            print(f"        {form!r}: {row!r},")
        print("    },")
    print("}")
    print(f"CAPPED = {capped!r}")


if __name__ == "__main__":
    main()
