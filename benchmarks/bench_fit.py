"""Benchmark (not a test): the per-rotor one-parameter fit against one eigen-solve, measured in the same run.

For the nine bundled rotors and the three core models (paper's Table 3 data):

* the fit's wall time (``fit_rotor``, per-mode diagnostic off; best of ``--repeats``);
* its eigen-solves (``FitResult.evaluations``);
* one eigen-solve of the same model (``solve_modes`` at the defaults, best of 5) and one
  exact Jacobian (``frequency_sensitivities``), so that every figure is also a ratio to an eigen-solve;
* the fit's time beyond its eigen-solves: the same fit with every solve served from a
  :class:`~rotor_id.modal.solve_cache.SolveCache` (``single.fit_rotor(..., solve_cache=)``) filled by a first run (the search, the
  summary and the flags; best of ``--repeats``; the store keeps each solve's sensitivities too, so the
  Jacobians' quadratic forms are not in this figure, as they were while the store kept modes alone).

What bounds the fit's time (``docs/fit_speed.md``): its evaluations times a solve, plus that overhead.

The machine may be shared: the load average is printed before and after; figures under load are not final.

Old vs new values: ``--write-reference FILE`` stores every fit's values, standard errors,
chi-square, intervals, flags and minima (JSON); ``--reference FILE`` compares this run's fits with
such a file and prints the largest relative differences (a speed change must leave them at rounding
level: :data:`VALUE_RTOL`). ``benchmarks/fit_reference.json`` holds the fits of the code before the
speed work (commit 9a00dad).
Run: ``python benchmarks/bench_fit.py [--repeats 5] [--cpu] [--reference benchmarks/fit_reference.json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

from rotor_id import __version__
from rotor_id.fit import fit_rotor, single
from rotor_id.io import load_modes, load_rotor
from rotor_id.modal.eigen import solve_modes
from rotor_id.modal.solve_cache import SolveCache
from rotor_id.modal.sensitivity import frequency_sensitivities
from rotor_id.models import build_model
from rotor_id.paper.tables import modes_table3_path, paper_rotor_names, rotor_file_stem, rotors_dir

MODELS = ("equivalent", "unbranched", "branched")
#: Old and new fits agree when values, standard errors, intervals and minima differ by less than this
#: relative amount and the values by less than :data:`VALUE_STDERR_TOL` of their standard error. The
#: search stops where the surrogate promises less than FTOL = 1e-10 relative decrease of the chi-square,
#: which leaves the value known to sqrt(2 FTOL (1 + chi2)) standard errors: 8e-4 at the largest chi-square
#: of these fits (about 3e3); rounding that moves an evaluated point can move the result that far.
VALUE_RTOL = 1e-6
VALUE_STDERR_TOL = 1e-3


def _summary(res) -> dict:
    """The figures of a fit compared between runs."""
    return {"values": [float(v) for v in res.values], "stderr": [float(v) for v in res.stderr],
            "ci95": [float(v) for v in res.ci95.ravel()], "chi2": float(res.chi2), "flags": list(res.flags),
            "minima": [float(v) for m in res.local_minima for v in m.values] if res.local_minima else [],
            "evaluations": int(res.evaluations)}


def _rel(a, b) -> float:
    if len(a) != len(b):
        return math.inf
    return max((abs(x - y) / max(abs(x), abs(y), 1e-300) for x, y in zip(a, b) if x != y), default=0.0)


def _compare(rows_new: dict, path: str) -> None:
    with open(path, encoding="utf-8") as fh:
        old = json.load(fh)
    print(f"\nold vs new fits ({path}): largest relative differences")
    worst = {"values": 0.0, "stderr": 0.0, "ci95": 0.0, "minima": 0.0, "chi2": 0.0}
    in_stderr = 0.0
    flag_diff, evals = [], []
    for key, new in rows_new.items():
        ref = old[key]
        for f in ("values", "stderr", "ci95", "minima"):
            worst[f] = max(worst[f], _rel(ref[f], new[f]))
        worst["chi2"] = max(worst["chi2"], _rel([ref["chi2"]], [new["chi2"]]))
        in_stderr = max([in_stderr] + [abs(a - b) / s for a, b, s in zip(ref["values"], new["values"], ref["stderr"]) if s > 0])
        if ref["flags"] != new["flags"]:
            flag_diff.append(f"{key}: {ref['flags']} -> {new['flags']}")
        evals.append((ref["evaluations"], new["evaluations"]))
    print("  " + "; ".join(f"{k} {v:.2e}" for k, v in worst.items())
          + f" ({'within' if max(worst.values()) <= VALUE_RTOL else 'OUTSIDE'} {VALUE_RTOL:g})")
    print(f"  values: largest difference {in_stderr:.2e} standard errors "
          f"({'within' if in_stderr <= VALUE_STDERR_TOL else 'OUTSIDE'} {VALUE_STDERR_TOL:g})")
    print(f"  flags differ: {flag_diff or 'none'}")
    print(f"  evaluations old -> new: median {statistics.median(e[0] for e in evals):.0f} -> "
          f"{statistics.median(e[1] for e in evals):.0f}; total {sum(e[0] for e in evals)} -> {sum(e[1] for e in evals)}")


def _best(fn, repeats: int, clock=time.perf_counter) -> float:
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cpu", action="store_true",
                    help="time with the process's CPU clock (less sensitive to a loaded machine) instead of wall time")
    ap.add_argument("--reference", help="compare the fits with this JSON file (from --write-reference)")
    ap.add_argument("--write-reference", help="write the fits' figures to this JSON file")
    args = ap.parse_args()
    print(f"clock: {'process CPU time' if args.cpu else 'wall time'}; each figure the best of its repeats "
          "(eigen-solves and Jacobians timed 10 at a time)")
    load = os.getloadavg()
    print(f"rotor_id {__version__} | {os.cpu_count()} CPUs | load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    measured = load_modes(modes_table3_path())
    rows, summaries = [], {}
    for name in paper_rotor_names():
        rotor = load_rotor(rotors_dir() / f"{rotor_file_stem(name)}.toml")
        for m in MODELS:
            model = build_model(rotor, m)
            data = measured[name]
            res = fit_rotor(model, data, per_mode=False, noise_model="measured")  # warm-up (CasADi, caches)
            summaries[f"{name}/{m}"] = _summary(res)
            clock = time.process_time if args.cpu else time.perf_counter
            t_fit = _best(lambda: fit_rotor(model, data, per_mode=False, noise_model="measured"), args.repeats, clock)
            modes = solve_modes(model, None, len(data))
            t_solve = _best(lambda: [solve_modes(model, None, len(data)) for _ in range(10)], 5, clock) / 10
            t_jac = _best(lambda: [frequency_sensitivities(modes) for _ in range(10)], 5, clock) / 10
            store = SolveCache()
            # noise_model="measured" is single.fit_rotor on the file's std_hz, which takes the store
            single.fit_rotor(model, data, per_mode=False, solve_cache=store)  # fills the store
            t_rest = _best(lambda: single.fit_rotor(model, data, per_mode=False, solve_cache=store), args.repeats, clock)
            rows.append((name, m, model.n_dof, res.evaluations, t_fit, t_solve, t_jac, t_rest,
                         ",".join(res.flags) or "-"))
    print(f"\n{'rotor':10s} {'model':11s} {'dofs':>5s} {'evals':>5s} {'fit ms':>7s} {'solve ms':>8s} {'jac ms':>7s} "
          f"{'fit/solve':>9s} {'rest ms':>7s} {'rest/solve':>10s}  flags")
    for name, m, dof, ne, tf, ts, tj, tr, flags in rows:
        print(f"{name:10s} {m:11s} {dof:5d} {ne:5d} {tf * 1e3:7.2f} {ts * 1e3:8.3f} {tj * 1e3:7.3f} {tf / ts:9.1f} "
              f"{tr * 1e3:7.2f} {tr / ts:10.2f}  {flags}")
    fit_ms = [r[4] * 1e3 for r in rows]
    ratio = [r[4] / r[5] for r in rows]
    print(f"\nfit: median {statistics.median(fit_ms):.1f} ms per rotor (min {min(fit_ms):.1f}, max {max(fit_ms):.1f}); "
          f"median {statistics.median(ratio):.1f} eigen-solves' time (min {min(ratio):.1f}, max {max(ratio):.1f})")
    print(f"evaluations (eigen-solves): median {statistics.median(r[3] for r in rows):.0f} "
          f"(min {min(r[3] for r in rows)}, max {max(r[3] for r in rows)})")
    rest = [r[7] / r[5] for r in rows]
    print(f"beyond the eigen-solves (every solve from a store): median {statistics.median(r[7] for r in rows) * 1e3:.2f} ms"
          f" = {statistics.median(rest):.2f} eigen-solves (min {min(rest):.2f}, max {max(rest):.2f})")
    print(f"one eigen-solve: median {statistics.median(r[5] for r in rows) * 1e3:.2f} ms; one Jacobian: median "
          f"{statistics.median(r[6] for r in rows) * 1e3:.2f} ms = "
          f"{statistics.median(r[6] / r[5] for r in rows):.2f} eigen-solves")
    if args.reference:
        _compare(summaries, args.reference)
    if args.write_reference:
        with open(args.write_reference, "w", encoding="utf-8") as fh:
            json.dump(summaries, fh, indent=1)
    load = os.getloadavg()
    print(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
