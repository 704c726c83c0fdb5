"""Benchmark (not a test): the per-rotor one-parameter fit against one eigen-solve, measured in the same run.

For the nine bundled rotors and the three core models (paper's Table 3 data):

* the fit's wall time (``fit_rotor``, per-mode diagnostic off; best of ``--repeats``);
* its eigen-solves (``FitResult.evaluations``);
* one eigen-solve of the same model (``solve_modes`` at the defaults, best of 5) and one
  exact Jacobian (``frequency_sensitivities``), so that every figure is also a ratio to an eigen-solve.

The machine may be shared: the load average is printed before and after; figures under load are not final.
Run: ``python benchmarks/bench_fit.py [--repeats 5] [--cpu]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

from rotor_id import __version__
from rotor_id.fit import fit_rotor
from rotor_id.io import load_modes, load_rotor
from rotor_id.modal.eigen import solve_modes
from rotor_id.modal.sensitivity import frequency_sensitivities
from rotor_id.models import build_model
from rotor_id.paper.tables import modes_table3_path, paper_rotor_names, rotor_file_stem, rotors_dir

MODELS = ("equivalent", "unbranched", "branched")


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
    args = ap.parse_args()
    print(f"clock: {'process CPU time' if args.cpu else 'wall time'}; each figure the best of its repeats "
          "(eigen-solves and Jacobians timed 10 at a time)")
    load = os.getloadavg()
    print(f"rotor_id {__version__} | {os.cpu_count()} CPUs | load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    measured = load_modes(modes_table3_path())
    rows = []
    for name in paper_rotor_names():
        rotor = load_rotor(rotors_dir() / f"{rotor_file_stem(name)}.toml")
        for m in MODELS:
            model = build_model(rotor, m)
            data = measured[name]
            res = fit_rotor(model, data, per_mode=False)  # warm-up (CasADi, caches)
            clock = time.process_time if args.cpu else time.perf_counter
            t_fit = _best(lambda: fit_rotor(model, data, per_mode=False), args.repeats, clock)
            modes = solve_modes(model, None, len(data))
            t_solve = _best(lambda: [solve_modes(model, None, len(data)) for _ in range(10)], 5, clock) / 10
            t_jac = _best(lambda: [frequency_sensitivities(modes) for _ in range(10)], 5, clock) / 10
            rows.append((name, m, model.n_dof, res.evaluations, t_fit, t_solve, t_jac, ",".join(res.flags) or "-"))
    print(f"\n{'rotor':10s} {'model':11s} {'dofs':>5s} {'evals':>5s} {'fit ms':>7s} {'solve ms':>8s} {'jac ms':>7s} "
          f"{'fit/solve':>9s}  flags")
    for name, m, dof, ne, tf, ts, tj, flags in rows:
        print(f"{name:10s} {m:11s} {dof:5d} {ne:5d} {tf * 1e3:7.2f} {ts * 1e3:8.3f} {tj * 1e3:7.3f} {tf / ts:9.1f}  {flags}")
    fit_ms = [r[4] * 1e3 for r in rows]
    ratio = [r[4] / r[5] for r in rows]
    print(f"\nfit: median {statistics.median(fit_ms):.1f} ms per rotor (min {min(fit_ms):.1f}, max {max(fit_ms):.1f}); "
          f"median {statistics.median(ratio):.1f} eigen-solves' time (min {min(ratio):.1f}, max {max(ratio):.1f})")
    print(f"evaluations (eigen-solves): median {statistics.median(r[3] for r in rows):.0f} "
          f"(min {min(r[3] for r in rows)}, max {max(r[3] for r in rows)})")
    print(f"one eigen-solve: median {statistics.median(r[5] for r in rows) * 1e3:.2f} ms; one Jacobian: median "
          f"{statistics.median(r[6] for r in rows) * 1e3:.2f} ms = "
          f"{statistics.median(r[6] / r[5] for r in rows):.2f} eigen-solves")
    load = os.getloadavg()
    print(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
