"""Benchmark (not a test): how the foundation operations scale with mesh size, and batch fitting.

Part 1, scaling. For the branched model of 560IIP, element lengths chosen to
give about 50, 100, 200, 500, 1000, 2000, 5000, 10000 and 20000 DOFs; at
each, the median wall time (of a few repeats, fewer at large sizes) of

- one model build (``build_model``),
- one eigen-solve (``solve_modes``, 4 elastic modes),
- one sensitivity evaluation (``frequency_sensitivities``),

then, per stage, the growth exponent ``b`` of ``t ~ n_dof^b`` (least squares
of log t on log n_dof) over the sizes above the dense/sparse threshold
(:data:`rotor_id.modal.eigen.DENSE_MAX_DOF`) and over all sizes. It also
prints where and why the eigen-solve switches from dense to sparse, and times
both eigen paths directly around the threshold. A size whose build exceeds
``--build-budget`` seconds is reported and ends the sweep.

Part 2, batch fitting. 200 reconstructed 560IIP variants (perturbed
:class:`~rotor_id.paper.reconstruction.Assumptions`: stacking factor, slot
fraction, ring sizes, shaft layout), each with synthetic data
(branched truth, random Kc, 0.5 % noise, a seed per variant), fitted with
:func:`rotor_id.fit.batch.fit_many` in this process (no executor) and on a
local pool of ``os.cpu_count()`` processes, and with ``--dask`` also on a Dask
``LocalCluster`` of as many worker processes (``client.get_executor()``,
loopback only); the throughput (rotors/s) and speed-up are measured in the same
run and the result lists are checked for identical floats. The CPU time used
(this process plus the pool's workers) is printed beside the wall time, so a
poor speed-up on a machine shared with other load can be told from overhead.
It also prints what one task ships (the pickled case) and returns (the
pickled :class:`~rotor_id.fit.result.FitResult`), in bytes: the figures of
``docs/scaling.md``.

Run from the repository root (about 3 minutes on 2 cores)::

    python benchmarks/bench_scaling.py [--variants 200] [--build-budget 60] [--skip-scaling] [--dask]
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import os
import pickle
import platform
import resource
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import casadi
import numpy as np
import scipy

import rotor_id
from rotor_id.errors import RotorIdError
from rotor_id.fit.batch import STATED_SIGMA, FitJob, fit_many
from rotor_id.io import load_rotor
from rotor_id.modal import eigen, frequency_sensitivities, solve_modes
from rotor_id.models import ModelSpec, build_model
from rotor_id.paper.reconstruction import Assumptions, reconstruct
from rotor_id.synthetic import synthesize

MODEL = "branched"
N_MODES = 4
ROTOR_FILE = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "560IIP.toml"
TARGET_DOFS = (50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000)
LAYOUTS = ("two_step", "stepped", "uniform")


def repeats_for(n_dof: int) -> int:
    return 7 if n_dof <= 1000 else 5 if n_dof <= 2000 else 3 if n_dof <= 5000 else 2


def median_time(func: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def exponent(n: list[int], t: list[float]) -> float:
    if len(n) < 2:
        return float("nan")
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def element_lengths(rotor) -> list[tuple[int, float]]:
    """(target, element length) per target DOF count, from a linear fit of n_dof on 1/h at small meshes."""
    L = rotor.shaft_length_m
    probes = [(n, build_model(rotor, MODEL, element_length_m=L / n).n_dof) for n in (20, 40, 80)]
    slope, intercept = np.polyfit([p[0] for p in probes], [p[1] for p in probes], 1)
    return [(target, L / max(1.0, (target - intercept) / slope)) for target in TARGET_DOFS]


def dense_sparse_why() -> str:
    """The ``#:`` comment above DENSE_MAX_DOF in eigen.py (the module docstring does not discuss it)."""
    lines = inspect.getsource(eigen).splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("DENSE_MAX_DOF"))
    comment = []
    for line in reversed(lines[:at]):
        if not line.startswith("#:"):
            break
        comment.insert(0, line[2:].strip())
    return " ".join(comment)


def part_scaling(rotor, build_budget_s: float) -> None:
    print(f"== Part 1: scaling, {MODEL} model of {rotor.name}, {N_MODES} modes ==")
    print(f"dense -> sparse switch: models with n_dof <= DENSE_MAX_DOF = {eigen.DENSE_MAX_DOF} use dense LAPACK "
          f"(scipy.linalg.eigh, driver gvx); above it, the banded shift-invert block Krylov solve (modal.shift_invert; ARPACK eigsh as its fallback).")
    print(f"why (eigen.py, comment on DENSE_MAX_DOF): {dense_sparse_why()}")
    first_line = (eigen.__doc__ or "").strip().splitlines()[0]
    print(f"(eigen.py module docstring: {first_line!r} -- it describes rigid-mode removal, not the switch)")
    build_model(rotor, MODEL)  # warm-up (imports, CasADi first use)
    sizes = element_lengths(rotor)
    print()
    print(f"{'target':>6} {'n_dof':>6} {'h_mm':>7} {'rep':>3} {'solver':>6} {'build_s':>9} {'eigen_s':>9} {'sens_s':>9}  f1_Hz")
    rows = []
    for target, h in sizes:
        reps = repeats_for(target)
        t0 = time.perf_counter()
        model = build_model(rotor, MODEL, element_length_m=h)
        first_build = time.perf_counter() - t0
        if first_build > build_budget_s:
            print(f"{target:>6} {model.n_dof:>6}: one build took {first_build:.1f} s > budget {build_budget_s:.0f} s; "
                  "stopping the sweep here")
            break
        t_build = statistics.median([first_build] + [median_time(lambda: build_model(rotor, MODEL, element_length_m=h), 1)
                                                     for _ in range(reps - 1)])
        modes = solve_modes(model, n_modes=N_MODES)  # warm-up
        t_eigen = median_time(lambda: solve_modes(model, n_modes=N_MODES), reps)
        frequency_sensitivities(modes)
        t_sens = median_time(lambda: frequency_sensitivities(modes), reps)
        solver = "dense" if model.n_dof <= eigen.DENSE_MAX_DOF else "sparse"
        rows.append((model.n_dof, t_build, t_eigen, t_sens))
        print(f"{target:>6} {model.n_dof:>6} {h * 1e3:>7.3f} {reps:>3} {solver:>6} {t_build:>9.4f} {t_eigen:>9.5f} "
              f"{t_sens:>9.5f}  {modes.frequencies_hz[0]:.3f}", flush=True)
    print()
    above = [r for r in rows if r[0] > eigen.DENSE_MAX_DOF]
    print(f"growth exponent b of t ~ n_dof^b (least squares in log-log); "
          f"'sparse' = the {len(above)} sizes above {eigen.DENSE_MAX_DOF} DOFs, 'all' = all {len(rows)} sizes:")
    for k, stage in ((1, "build"), (2, "eigen"), (3, "sensitivity")):
        b_above = exponent([r[0] for r in above], [r[k] for r in above])
        b_all = exponent([r[0] for r in rows], [r[k] for r in rows])
        print(f"  {stage:<12} sparse {b_above:5.2f}   all {b_all:5.2f}")

    print()
    print("both eigen paths timed directly on the same matrices (median of 5, 6 eigenpairs incl. rigid):")
    print(f"{'n_dof':>6} {'dense_s':>9} {'sparse_s':>9}")
    for target, h in sizes[:5]:
        model = build_model(rotor, MODEL, element_length_m=h)
        p = model.default_values()
        kd, md = model.matrices(p)
        ks, ms = model.sparse_matrices(p)
        shift = -eigen.SHIFT_FRACTION * eigen._first_eigenvalue_estimate(ks, ms, model.node_x_m, model.n_dof)
        n_want = N_MODES + 4
        t_d = median_time(lambda: eigen.solve_eigenproblem(kd, md, n_want), 5)
        t_s = median_time(lambda: eigen.solve_eigenproblem_sparse(ks, ms, n_want, shift), 5)
        print(f"{model.n_dof:>6} {t_d:>9.5f} {t_s:>9.5f}")


def cpu_seconds() -> float:
    """CPU time of this process plus its finished children (the pool's workers), s."""
    me = time.process_time()
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me + ch.ru_utime + ch.ru_stime


def variant(i: int, base_rotor: str) -> tuple[object, float]:
    """Variant ``i``: a reconstruction under perturbed assumptions, and its truth Kc (deterministic in ``i``)."""
    rng = np.random.default_rng(10_000 + i)
    for _ in range(20):
        a = Assumptions(
            stacking_factor=rng.uniform(0.93, 0.98),
            slot_fraction=rng.uniform(0.38, 0.52),
            ring_outer_over_phi_ch=rng.uniform(0.90, 0.97),
            ring_length_over_phi_ch=rng.uniform(0.07, 0.13),
            shaft_layout=LAYOUTS[int(rng.integers(len(LAYOUTS)))],
        )
        kc = 10.0 ** rng.uniform(9.0, 11.0)
        try:
            rotor = reconstruct(base_rotor, a)
        except RotorIdError:
            continue
        return dataclasses.replace(rotor, name=f"{base_rotor}-v{i:03d}"), kc
    raise RuntimeError(f"no valid variant {i}")


def _same(a, b) -> bool:
    return all(np.array_equal(x.values, y.values) and np.array_equal(x.model_hz, y.model_hz) and x.chi2 == y.chi2
               for x, y in zip(a, b))


def _timed_fit(label: str, cases, cpu_label: str = "CPU here + pool", **run) -> tuple[list, float]:
    t0, c0 = time.perf_counter(), cpu_seconds()
    results = fit_many(cases, MODEL, progress=sys.stderr.isatty(), **run)
    wall = time.perf_counter() - t0
    cpu = cpu_seconds() - c0
    print(f"{label:<28} {wall:8.2f} s wall  {len(cases) / wall:6.1f} rotors/s  ({wall / len(cases) * 1e3:.0f} ms per "
          f"rotor)  {cpu:.2f} s {cpu_label} = {cpu / wall:.2f} cores busy", flush=True)
    return results, wall


def part_batch(n_variants: int, base_rotor: str, use_dask: bool) -> None:
    print()
    print(f"== Part 2: fit_many on {n_variants} {base_rotor} variants ({MODEL}, 4 modes, 0.5 % noise) ==")
    t0 = time.perf_counter()
    cases = []
    for i in range(n_variants):
        rotor, kc = variant(i, base_rotor)
        data = synthesize(rotor, MODEL, {"Kc": kc}, n_modes=N_MODES, relative_noise=0.005, seed=i)
        cases.append((rotor, data.modes))
    layouts = {}
    for rotor, _ in cases:
        layouts[len(rotor.segments)] = layouts.get(len(rotor.segments), 0) + 1
    print(f"synthesized {len(cases)} cases in {time.perf_counter() - t0:.1f} s (segments per shaft: {dict(sorted(layouts.items()))})")
    n_cpu = os.cpu_count() or 1
    serial, t_serial = _timed_fit("in this process", cases)
    pooled, t_pool = _timed_fit(f"local pool, {n_cpu} processes", cases, workers=n_cpu)
    print(f"speed-up {n_cpu} processes vs in-process: {t_serial / t_pool:.2f}x (ideal {n_cpu}x); "
          f"identical floats: {_same(serial, pooled)}")
    if use_dask:
        from distributed import Client, LocalCluster

        with LocalCluster(n_workers=n_cpu, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("rotor_id.fit.batch"))  # workers import the package before timing
            on_dask, t_dask = _timed_fit(f"Dask LocalCluster, {n_cpu} workers", cases, executor=client.get_executor(),
                                         cpu_label="CPU of client + scheduler (this process; workers not counted)")
        print(f"speed-up Dask vs in-process: {t_serial / t_dask:.2f}x; identical floats: {_same(serial, on_dask)}")
    job = FitJob(cases[0][0], cases[0][1], ModelSpec(MODEL), STATED_SIGMA)  # what fit_many ships per case
    print(f"one task ships {len(pickle.dumps(job))} bytes (pickled FitJob: Rotor + MeasuredModes + ModelSpec + "
          f"FitOptions) and returns "
          f"{len(pickle.dumps(serial[0]))} bytes (pickled FitResult)")
    kc = np.array([r.values[0] for r in serial])
    conv = sum(r.converged for r in serial)
    print("(a speed-up well below the ideal with 'cores busy' well below the worker count means the machine's cores "
          "were taken by other load; compare the load average printed at the start)")
    print(f"fits converged {conv}/{len(cases)}; fitted Kc range {kc.min():.3g} .. {kc.max():.3g} N/m")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=200)
    parser.add_argument("--build-budget", type=float, default=60.0, help="stop the sweep after a build slower than this, s")
    parser.add_argument("--skip-scaling", action="store_true")
    parser.add_argument("--skip-batch", action="store_true")
    parser.add_argument("--dask", action="store_true", help="also time fit_many on a Dask LocalCluster (needs rotor_id[dask])")
    args = parser.parse_args(argv)
    t_start = time.perf_counter()
    rotor = load_rotor(ROTOR_FILE)
    try:
        load = "load average (1 min) %.2f" % os.getloadavg()[0]
    except OSError:
        load = "load average unavailable"
    print(f"rotor_id {rotor_id.__version__} | Python {platform.python_version()} | numpy {np.__version__} | "
          f"scipy {scipy.__version__} | casadi {casadi.__version__} | {platform.machine()}, {os.cpu_count()} CPUs | {load}")
    if not args.skip_scaling:
        part_scaling(rotor, args.build_budget)
    if not args.skip_batch:
        part_batch(args.variants, "560IIP", args.dask)
    try:
        load_end = "%.2f" % os.getloadavg()[0]
    except OSError:
        load_end = "unavailable"
    print(f"\ntotal {time.perf_counter() - t_start:.0f} s; load average (1 min) at the end {load_end}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
