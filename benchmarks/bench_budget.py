"""Benchmark (not a test): what the error budget buys and costs, measured in one run.

1. Coverage: clean exact-reference data (``rotor_id.synthetic``, no FE code; 225IIP, branched
   truth Kc = 7e10 N/m, four modes) with a test-to-test frequency scatter of ``--scatter`` (0.5 %)
   that the file does not state: its ``std_hz`` is 10x smaller. Over ``--seeds`` seeds, the
   fraction whose 95 % interval covers the truth: under the budget the quoted one (Birge-scaled
   where ``lack_of_fit``, else formal) and the formal one; under ``measured`` the formal one.
   With a binomial 95 % range of the fraction (Wilson).
2. False flags: the same truth with a scatter equal to the stated ``std_hz`` (``--scatter``),
   repeatability 0 (the budget then states the data's noise plus the model's own parts): the
   fraction flagged ``lack_of_fit`` (nominal 1 % at most: the model-form part is a swap the truth
   does not make, so the test is conservative), and the same with the default repeatability.
3. Time of one fit (per-mode values on, as ``rotor-id fit``): budget vs measured, median of
   ``--repeats``, with the load average; and with 13 stations of shapes (exact-reference shapes,
   amplitude noise 0.2 % of the largest |amplitude| stated as ``amplitude_std``): ``measured``, the
   budget with the shapes' sigma given (their ``amplitude_std``: the frequencies' budget alone), and
   the budget with the shapes' budget (the default): the last two's ratio is the shapes' part's cost.
   And the shapes' budget entered as a sigma per station (each part's |value|, root-sum-square: how
   it entered before its model parts became rank-one terms of a covariance per mode), by replacing
   ``ShapeErrorBudget.as_noise`` in this process only for that run: the default's ratio to it is the
   covariance's cost (its Cholesky factor and the whitening's triangular solves).

Run: ``python benchmarks/bench_budget.py [--seeds 60] [--scatter 0.005] [--repeats 5] [--timing-only]``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import statistics
import time

import numpy as np

from rotor_id.fit import fit_rotor
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.io import load_rotor
from rotor_id.synthetic import synthesize

TRUTH_KC = 7.0e10


def wilson(k: int, n: int) -> tuple[float, float]:
    z = 1.96
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def covers(ci, truth: float = TRUTH_KC) -> bool:
    return bool(ci[0] <= truth <= ci[1])


def data(rotor, seed: int, scatter: float, stated_fraction: float):
    modes = synthesize(rotor, "branched", {"Kc": TRUTH_KC}, relative_noise=scatter, seed=seed).modes
    return dataclasses.replace(modes, std_hz=modes.std_hz * stated_fraction)


def coverage(model, rotor, seeds: int, scatter: float, repeatability_pct: float | None = None) -> dict[str, int]:
    counts = {"budget_quoted": 0, "budget_formal": 0, "budget_birge": 0, "measured_formal": 0, "lack_of_fit": 0}
    for seed in range(seeds):
        d = data(rotor, seed, scatter, 0.1)
        b = fit_rotor(model, d, repeatability_pct=repeatability_pct)
        m = fit_rotor(model, d, noise_model="measured")
        birge = b.noise_test.ci95_birge[0]
        counts["budget_quoted"] += covers(birge if b.noise_test.quote == "birge" else b.ci95[0])
        counts["budget_formal"] += covers(b.ci95[0])
        counts["budget_birge"] += covers(birge)
        counts["measured_formal"] += covers(m.ci95[0])
        counts["lack_of_fit"] += "lack_of_fit" in b.flags
    return counts


def false_flags(model, rotor, seeds: int, scatter: float, repeatability_pct: float | None) -> int:
    return sum("lack_of_fit" in fit_rotor(model, data(rotor, 1000 + s, scatter, 1.0), repeatability_pct=repeatability_pct).flags
               for s in range(seeds))


def timing(model, rotor, repeats: int) -> dict[str, float]:
    d = data(rotor, 7, 0.005, 0.1)
    out = {}
    for noise in ("measured", "budget"):
        fit_rotor(model, d, noise_model=noise)  # warm-up
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            fit_rotor(model, d, noise_model=noise)
            times.append(time.perf_counter() - t)
        out[noise] = statistics.median(times)
    return out


SHAPE_NOISE = 0.002


def shape_timing(model, rotor, repeats: int) -> dict[str, float]:
    x = np.linspace(0.005, rotor.shaft_length_m - 0.005, 13)
    test = synthesize(rotor, "branched", {"Kc": TRUTH_KC}, relative_noise=0.0005, seed=7, positions_m=x,
                      shape_noise=SHAPE_NOISE)
    shapes = dataclasses.replace(test.shapes, amplitude_std=tuple(np.full(x.size, SHAPE_NOISE) for _ in test.shapes.labels))
    given = {lab: np.full(x.size, SHAPE_NOISE) for lab in shapes.labels}
    runs = {"measured": dict(noise_model="measured"), "budget, shapes' sigma given": dict(shape_sigma=given),
            "budget, shapes' budget per station": {}, "budget, shapes' budget": {}}
    out = {}
    for name, kw in runs.items():
        with _per_station_sigma(name.endswith("per station")):
            fit_rotor(model, test.modes, shapes, **kw)  # warm-up
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                fit_rotor(model, test.modes, shapes, **kw)
                times.append(time.perf_counter() - t)
        out[name] = statistics.median(times)
    return out


@contextlib.contextmanager
def _per_station_sigma(active: bool):
    """While active, the shapes' budget enters a fit as its total per station (a diagonal sigma)."""
    from rotor_id.budget.shape_budget import ShapeErrorBudget

    real = ShapeErrorBudget.as_noise
    if active:
        ShapeErrorBudget.as_noise = lambda self: dict(zip(self.labels, self.total))
    try:
        yield
    finally:
        ShapeErrorBudget.as_noise = real


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=60)
    ap.add_argument("--scatter", type=float, default=0.005)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--timing-only", action="store_true", help="the timings only (no coverage, no false flags)")
    args = ap.parse_args()
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    model = build_model(rotor, "branched")
    print(f"load before: {os.getloadavg()}")
    t = timing(model, rotor, args.repeats)
    print(f"fit time (median of {args.repeats}): measured {t['measured'] * 1e3:.0f} ms, budget {t['budget'] * 1e3:.0f} ms, "
          f"ratio {t['budget'] / t['measured']:.1f}")
    ts = shape_timing(model, rotor, args.repeats)
    full, given = ts["budget, shapes' budget"], ts["budget, shapes' sigma given"]
    diagonal = ts["budget, shapes' budget per station"]
    print(f"fit time with 13 stations of shapes (median of {args.repeats}): "
          + ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in ts.items())
          + f"; shapes' budget / shapes' sigma given {full / given:.2f}, / measured {full / ts['measured']:.1f}, "
          f"covariance / per station {full / diagonal:.2f}")
    print(f"load after the timings: {os.getloadavg()}")
    if args.timing_only:
        return
    n = args.seeds
    for pct in (None, 100 * args.scatter):
        c = coverage(model, rotor, n, args.scatter, pct)
        label = "default" if pct is None else f"{pct:g} % (= the scatter)"
        print(f"coverage of Kc = {TRUTH_KC:.0e} over {n} seeds, scatter {args.scatter:.2%}, std_hz stated "
              f"{args.scatter / 10:.3%}, repeatability {label}:")
        for key in ("budget_quoted", "budget_formal", "budget_birge", "measured_formal"):
            lo, hi = wilson(c[key], n)
            print(f"  {key:16s} {c[key]:3d}/{n} = {c[key] / n:.2f}  (95 % range {lo:.2f}-{hi:.2f})")
        print(f"  lack_of_fit flagged {c['lack_of_fit']}/{n}")
    for pct in (0.0, None):
        k = false_flags(model, rotor, n, args.scatter, pct)
        lo, hi = wilson(k, n)
        label = "0" if pct is not None else "default"
        print(f"false lack_of_fit, clean data at the stated {args.scatter:.2%} noise, repeatability {label}: "
              f"{k}/{n} = {k / n:.3f} (95 % range {lo:.3f}-{hi:.3f})")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
