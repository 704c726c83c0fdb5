"""Benchmark (not a test): the model-form part of the error budget before and after the layer and
ring swaps, and what it does to the fitted Kc interval, measured in one run.

"before" is the budget as it was, the shear-coefficient swap alone (the budget's swapped models
filtered to ``shear_formula``); "after" is the package's budget (``shear_formula``, ``layer_form``,
``ring_form``). For each rotor (``--rotors``, default 225IIP 560IIP) and the branched model, two data
sets: the paper's Table 3 frequencies, and exact-reference data (``rotor_id.synthetic``, no FE code;
truth Kc = 7e10 N/m, ``--noise`` relative scatter stated as ``std_hz``, seed 0). Printed: the
model-form part per mode before and after, each swap's share after, and the fit's Kc with its
formal and Birge-scaled 95 % intervals and the quoted one, before and after. Last, the median time
of one fit as ``rotor-id fit`` makes it (per-mode values on) under ``measured``, the budget before
and after (the swaps' models are built once per fit: two more builds after).

Run: ``python benchmarks/bench_model_form.py [--rotors 225IIP 560IIP] [--noise 0.001]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import numpy as np

import rotor_id.fit.budgeted as budgeted
from rotor_id.budget.compute import budget_models
from rotor_id.fit import fit_rotor
from rotor_id.io import load_modes, load_rotor
from rotor_id.models import build_model
from rotor_id.paper.tables import modes_table3_path, rotor_file_stem, rotors_dir
from rotor_id.synthetic import synthesize

TRUTH_KC = 7.0e10


def _shear_only(model, **kw):
    """The budget's models as before this change: the shear swap alone."""
    models = budget_models(model, **kw)
    if models.swapped is None:
        return models
    return dataclasses.replace(models, swapped=tuple(s for s in models.swapped if s[0] == "shear_formula"))


def _fit(model, data, before: bool, per_mode: bool = False):
    original = budgeted.budget_models
    budgeted.budget_models = _shear_only if before else original
    try:
        return fit_rotor(model, data, per_mode=per_mode)
    finally:
        budgeted.budget_models = original


def _timing(model, data, repeats: int) -> None:
    """Median wall time of one fit as ``rotor-id fit`` makes it (per-mode values on), the three ways."""
    ways = {"measured": lambda: fit_rotor(model, data, noise_model="measured"),
            "budget before": lambda: _fit(model, data, True, True), "budget after": lambda: _fit(model, data, False, True)}
    times = {k: [] for k in ways}
    for _ in range(repeats):
        for name, run in ways.items():
            t0 = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    print("\n== time of one fit (per-mode values on), median of " + str(repeats) + ": " + ", ".join(
        f"{k} {1e3 * v:.0f} ms" for k, v in med.items())
          + f"; after / before {med['budget after'] / med['budget before']:.2f}, after / measured "
            f"{med['budget after'] / med['measured']:.2f}")


def _interval(ci) -> str:
    return f"[{ci[0]:.4g}, {ci[1]:.4g}]"


def _case(title: str, model, data) -> None:
    print(f"\n== {title}")
    fits = {when: _fit(model, data, when == "before") for when in ("before", "after")}
    after = fits["after"].error_budget
    print("  mode  f_meas_Hz  model_form_before_Hz  model_form_after_Hz  " + "  ".join(f"{s}_Hz" for s in after.model_form_swaps))
    before = fits["before"].error_budget
    for i, label in enumerate(after.mode_labels):
        swaps = "  ".join(f"{after.model_form_by_swap[j, i]:{len(s) + 3}.4g}" for j, s in enumerate(after.model_form_swaps))
        print(f"  {label:4d}  {after.measured_hz[i]:9.2f}  {before.model_form_hz[i]:20.4g}  {after.model_form_hz[i]:19.4g}  {swaps}")
    print("  (the model-form parts at each fit's own point; total budget per mode before: "
          + ", ".join(f"{v:.3g}" for v in before.total_hz) + " Hz; after: " + ", ".join(f"{v:.3g}" for v in after.total_hz) + " Hz)")
    widths = {}
    for when, res in fits.items():
        test = res.noise_test
        quoted = test.ci95_birge[0] if test.quote == "birge" else res.ci95[0]
        widths[when] = np.log10(quoted[1] / quoted[0]) if quoted[0] > 0 else np.inf
        print(f"  {when:6s}: Kc = {res.values[0]:.4g} N/m, formal 95% {_interval(res.ci95[0])}, Birge 95% "
              f"{_interval(test.ci95_birge[0])}, quoted {test.quote}; chi2 {res.chi2:.3g} on {test.dof} dof, "
              f"flags: {', '.join(res.flags) or 'none'}")
    print(f"  quoted interval width (decades of Kc): before {widths['before']:.4g}, after {widths['after']:.4g}, "
          f"ratio {widths['after'] / widths['before']:.3g}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rotors", nargs="+", default=["225IIP", "560IIP"])
    ap.add_argument("--noise", type=float, default=0.001, help="relative frequency scatter of the synthetic data (stated)")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the timed fit (first rotor, synthetic data)")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    table3 = load_modes(modes_table3_path())
    for name in args.rotors:
        rotor = load_rotor(rotors_dir() / f"{rotor_file_stem(name)}.toml")
        model = build_model(rotor, "branched")
        _case(f"{name} branched, the paper's Table 3 frequencies", model, table3[name])
        synthetic = synthesize(rotor, "branched", {"Kc": TRUTH_KC}, relative_noise=args.noise, seed=0).modes
        _case(f"{name} branched, exact-reference data, truth Kc = {TRUTH_KC:.3g} N/m, {args.noise:.2%} scatter stated",
              model, synthetic)
    rotor = load_rotor(rotors_dir() / f"{rotor_file_stem(args.rotors[0])}.toml")
    _timing(build_model(rotor, "branched"), synthesize(rotor, "branched", {"Kc": TRUTH_KC}, relative_noise=args.noise,
                                                       seed=0).modes, args.repeats)
    load = os.getloadavg()
    print(f"\nload average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
