"""Benchmark (not a test): the chain a user runs, hammer-test FRFs -> ``modal`` -> ``fit`` -> ``diagnose``.

Truths: the exact, mesh-free reference solver only (tests/diagnosis_cases.py's ``truth``: the
branched rotor at ``Kc = KC_TRUE``, a hidden effect in the reference's own terms), never the
fitted FE code. Per seed, the impact test is made as a real one is and carries two errors that
no file states:

- **FRF noise**: complex Gaussian, ``--frf-noise`` (default 1 %) of each FRF's RMS magnitude,
  independent per line (``rotor_id.synthetic_frf.modal_superposition_accelerance``);
- **test-to-test scatter**: each mode's natural frequency x (1 + N(0, ``--scatter``)) (default
  0.3 %), independent per mode and seed: the sling, the temperature, the day. The FRFs of one
  seed are one test.

Stations: ``--stations`` (default 13) from 5 mm inside each shaft end, the hammer at the first;
damping ratio 1 %; the band up to 1.15 x the fourth elastic frequency, 0.5 Hz lines.

Each command runs as a user types it (``rotor_id.cli.main`` with the same arguments, in
the worker process; ``--subprocess``: a real ``rotor-id`` process each), with the default
options plus ``--noise-model X`` for each model in ``--noise-models`` (none given: the
command's default only). Printed per case and noise model: the share of seeds where ``diagnose``
says ``consistent`` (clean rotors; target >= 95 %) or names the hidden cause (others), the
coverage of the truth's ``Kc`` by ``fit``'s 95 % interval (target 90-98 %), its median relative
width, the median reduced chi-square, and the seconds per seed. Coverage counts seeds whose
chain ran; a failing command is counted and its message's first line printed.

Each seed prints one line as it ends (flush), so a run stopped early still reports what it did;
``--rows FILE`` also writes each seed's row as a JSON line (``--summarise FILE`` prints their summary
again). "Kc covered" is the interval the report quotes (Birge-scaled where the noise test flags
``lack_of_fit``, else the formal one); "formal covered" the formal one always. ``--fit-only MODEL ...``: for those
noise models ``diagnose`` is not run (only the coverage of ``fit``'s interval is wanted; ``diagnose``
under ``measured`` takes ~7x longer per seed). ``--cause-seeds N``: seeds for the cases with a
hidden cause (default ``--seeds``). Rates carry their Clopper-Pearson 95 % interval.

**Strength.** By default each hidden cause is at the "above" strength of tests/diagnosis_cases.py.
``--limit-multiples K ...``: at ``K x s50`` instead, ``s50`` the noise test's 50 % power limit of that
cause on this rotor as this chain sees it (docs/detection_limit.md: noncentral chi-square; frequencies
only unless ``--shapes``, then the shapes' stated noise of tests/diagnosis_cases.py; sigma the budget
of the noise-free clean truth whose ``std_hz`` is :data:`STATED_STD` x f, about what ``modal`` states),
computed by benchmarks/bench_detection_power.py's ``detection_limit`` and printed first.

Run: ``PYTHONPATH=src python benchmarks/bench_end_to_end.py [--seeds 100] [--workers 2]
[--cases clean end_body_left ...] [--noise-models budget measured] [--fit-only measured]
[--cause-seeds 10] [--rows FILE] [--shapes [--shape-repeatability-pct P]] [--subprocess]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import diagnosis_cases as dc  # noqa: E402

from rotor_id.fleet.scores import clopper_pearson  # noqa: E402
from rotor_id.parallel import map_cases  # noqa: E402
from rotor_id.reference import mass_normalised_deflection_at, solve_reference  # noqa: E402
from rotor_id.synthetic_frf import grid_datasets, modal_superposition_accelerance, uff_bytes  # noqa: E402

ROTOR = "400IIP"
ROTOR_FILE = Path(__file__).resolve().parents[1] / "measurements" / "rotors" / f"{ROTOR}.toml"
#: case -> (truth form, the cause diagnose should name) at the "above" strength of tests/diagnosis_cases.py
#: (its STRENGTHS: set with the measured std_hz and shapes, the former definition of docs/detection_limit.md)
CASES = {
    "clean": (None, "consistent"),
    "end_body_left": ("end_body_left", "end_mass_left"),
    "loose_left_end": ("loose_left_end", "contact_profile"),
    "core_position": ("core_position", "core_position"),
}
#: The ``std_hz`` (x f) of the clean truth whose budget is the sigma of ``--limit-multiples``' limits:
#: ``modal``'s stated uncertainty is 1e-5 of f or less (docs/error_budget.md), so the budget is its other parts.
STATED_STD = 1e-5
DAMPING_RATIO = 0.01
DF_HZ = 0.5


@dataclass(frozen=True)
class Job:
    case: str
    seed: int
    frf_noise: float
    scatter: float
    n_stations: int
    noise_model: str | None
    shapes: bool
    subprocess: bool
    fit_only: bool = False
    no_heldout: bool = False
    shape_repeatability_pct: float | None = None
    strength: float | None = None  # the hidden cause's strength (None: the "above" one)
    multiple: float | None = None  # strength / s50 (reported)


def _cli(args: list[str], use_subprocess: bool) -> tuple[int, str, str]:
    if use_subprocess:
        done = subprocess.run(["rotor-id", *args], capture_output=True, text=True, stdin=subprocess.DEVNULL)
        return done.returncode, done.stdout, done.stderr
    from rotor_id.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def impact_test_bytes(job: Job) -> tuple[bytes, float]:
    """The UFF bytes of one seed's impact test, and the truth's Kc."""
    rot = dc.rotor(ROTOR)
    form = CASES[job.case][0]
    strength = dc._strength(ROTOR, form, "above") if job.strength is None and form is not None else job.strength
    effects = () if form is None else ((form, strength),)
    ref = dc.truth(rot, effects)
    modes = solve_reference(ref, 8)
    f_max = 1.15 * float(modes.frequencies_hz[3])
    keep = modes.frequencies_hz < f_max
    x = np.linspace(0.005, rot.shaft_length_m - 0.005, job.n_stations)
    phi = mass_normalised_deflection_at(modes, x, "surface")[:, keep]
    rng = np.random.default_rng(job.seed)
    natural = modes.frequencies_hz[keep] * (1.0 + job.scatter * rng.standard_normal(int(keep.sum())))
    freq = np.arange(0.0, f_max, DF_HZ)
    H = modal_superposition_accelerance(freq, natural_hz=natural, damping_ratios=np.full(natural.size, DAMPING_RATIO),
                                        response_shapes=phi, reference_shapes=phi[:1], noise=job.frf_noise,
                                        seed=int(rng.integers(2**31)))
    nodes = list(range(1, x.size + 1))
    return uff_bytes(grid_datasets(freq, H, response_nodes=nodes, reference_nodes=[1], binary=True,
                                   positions_m=dict(zip(nodes, x)))), dc.KC_TRUE


def run_one(job: Job) -> dict:
    """One seed's chain; never raises (an exception is a failed row); prints the seed's line as it ends."""
    t0 = time.perf_counter()
    try:
        out = _chain(job)
    except Exception as err:  # counted as a failure of the chain, not of the benchmark
        out = {"case": job.case, "seed": job.seed, "noise_model": job.noise_model or "default", "kc_true": dc.KC_TRUE,
               "failed": f"exception {type(err).__name__}: {err}"}
    out["multiple"] = job.multiple
    out["seconds"] = time.perf_counter() - t0
    print(_seed_line(out), flush=True)
    return out


def _seed_line(r: dict) -> str:
    head = f"  {_case_label(r):15s} {r['noise_model']:9s} seed {r['seed']:4d} {r['seconds']:6.1f} s: "
    if "failed" in r:
        return head + r["failed"]
    lo, hi = _interval(r["fit"])
    verdict = "-" if r.get("diagnose") is None else (r["diagnose"]["verdict"] + " " + "+".join(r["diagnose"]["causes"]))
    return head + f"Kc 95% [{lo:.4g}, {hi:.4g}] {'covers' if lo <= r['kc_true'] <= hi else 'MISSES'}; diagnose: {verdict}"


def _interval(fit: dict, which: str = "quoted") -> tuple[float, float]:
    """``fit``'s 95 % interval of Kc: ``"formal"``, or ``"quoted"`` (the Birge-scaled one where the noise test
    says to quote it, :mod:`rotor_id.fit.lack_of_fit`, as the report prints it; else the formal one)."""
    test = fit.get("noise_test")
    if which == "quoted" and test is not None and test["quote"] == "birge":
        lo, hi = test["ci95_birge"][0]
    else:
        lo, hi = fit["ci95"][0] if isinstance(fit["ci95"][0], list) else fit["ci95"]
    return float(lo), float(hi)


def _rate(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} [{lo:.0%}-{hi:.0%}]"


def _chain(job: Job) -> dict:
    data, kc_true = impact_test_bytes(job)
    extra = [] if job.noise_model is None else ["--noise-model", job.noise_model]
    if job.shape_repeatability_pct is not None:
        extra += ["--shape-repeatability-pct", f"{job.shape_repeatability_pct:g}"]
    with tempfile.TemporaryDirectory() as tmp:
        uff, modes, shapes = (Path(tmp) / n for n in ("test.uff", "MODES.csv", "SHAPES.csv"))
        uff.write_bytes(data)
        steps = {
            "modal": ["modal", str(uff), "--rotor", str(ROTOR_FILE), "--model", "branched", "--out", str(modes),
                      "--shapes-out", str(shapes), "--quiet"],
            "fit": ["fit", str(ROTOR_FILE), str(modes), "--model", "branched", "--json", *extra]
                   + (["--shapes", str(shapes)] if job.shapes else []),
            "diagnose": ["diagnose", str(ROTOR_FILE), str(modes), "--json", *extra]
                        + (["--shapes", str(shapes)] if job.shapes else []) + (["--no-heldout"] if job.no_heldout else []),
        }
        if job.fit_only:
            del steps["diagnose"]
        out: dict = {"case": job.case, "seed": job.seed, "noise_model": job.noise_model or "default"}
        for step, args in steps.items():
            code, stdout, stderr = _cli(args, job.subprocess)
            if code != 0:
                out["failed"] = f"{step}: exit {code}: {(stderr.strip().splitlines() or ['(no message)'])[-1]}"
                break
            out[step] = json.loads(stdout) if step != "modal" else None
    out["kc_true"] = kc_true
    return out


def named_cause(diagnosis: dict, expect: str) -> bool:
    """Whether ``diagnose``'s JSON names ``expect``: among its causes, or as the undetermined side of one
    (``end_mass`` with ``sides = {"end_mass": "undetermined"}`` and ``expect`` among its ``alternatives``:
    the rotor is mirror-symmetric and frequencies alone cannot tell the ends apart)."""
    if expect in diagnosis["causes"]:
        return True
    sides = diagnosis.get("sides") or {}
    return any(sides.get(c) == "undetermined" and expect.startswith(c + "_") and expect in (diagnosis.get("alternatives") or [])
               for c in diagnosis["causes"])  # only the sided form of the sideless cause (not any alternative)


def _case_label(r: dict) -> str:
    return r["case"] + (f" {r['multiple']:g}x s50" if r.get("multiple") is not None else "")


def summarise(rows: list[dict]) -> None:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((_case_label(r), r["noise_model"]), []).append(r)
    print(f"{'case':16s} {'noise model':12s} {'ran':>5s} {'verdict ok [95% CI]':>22s} {'Kc covered [95% CI]':>22s} "
          f"{'formal covered':>22s} {'lack_of_fit':>11s} {'median width %':>15s} {'median chi2/dof':>16s} {'s/seed':>7s}")
    for (case, nm), rs in sorted(groups.items()):
        ok = [r for r in rs if "failed" not in r]
        diagnosed = [r for r in ok if r.get("diagnose") is not None]
        expect = CASES[rs[0]["case"]][1]
        if expect == "consistent":
            hits = sum(r["diagnose"]["verdict"] == "consistent" for r in diagnosed)
        else:
            hits = sum(named_cause(r["diagnose"], expect) for r in diagnosed)
        covered, formal, flagged, widths, red = 0, 0, 0, [], []
        for r in ok:
            lo, hi = _interval(r["fit"])
            covered += lo <= r["kc_true"] <= hi
            flo, fhi = _interval(r["fit"], "formal")
            formal += flo <= r["kc_true"] <= fhi
            flagged += "lack_of_fit" in r["fit"].get("flags", [])
            widths.append(100 * (hi - lo) / r["kc_true"])
            if r["fit"].get("dof"):
                red.append(r["fit"]["chi2"] / r["fit"]["dof"])
        print(f"{case:16s} {nm:12s} {len(ok):5d} {_rate(hits, len(diagnosed)):>22s} {_rate(covered, len(ok)):>22s} "
              f"{_rate(formal, len(ok)):>22s} {flagged:11d} "
              f"{statistics.median(widths) if widths else float('nan'):15.3g} "
              f"{statistics.median(red) if red else float('nan'):16.3g} {statistics.median(r['seconds'] for r in rs):7.1f}")
        named: dict[str, int] = {}
        for r in diagnosed:
            key = r["diagnose"]["verdict"] + (": " + "+".join(r["diagnose"]["causes"]) if r["diagnose"]["causes"] else "")
            named[key] = named.get(key, 0) + 1
        if named:
            print("    diagnose said: " + ", ".join(f"{k} x{v}" for k, v in sorted(named.items(), key=lambda kv: -kv[1])))
        for r in rs:
            if "failed" in r:
                print(f"    seed {r['seed']}: {r['failed']}")


def _limit_strengths(cases, multiples, shapes: bool) -> dict[str, list[tuple[float, float]]]:
    """Case -> [(k, k x s50)] for each multiple (module docstring), the limits printed; ``{}`` without multiples."""
    if not multiples:
        return {}
    from bench_detection_power import detection_limit  # the same limit as the hit-rate curve's
    from rotor_id.discrepancy.statistics import detection_noncentrality

    out = {}
    for case in cases:
        form = CASES[case][0]
        if form is None:
            continue
        lim = detection_limit(dc.rotor(ROTOR), form, shapes, stated_std=STATED_STD)
        above = dc._strength(ROTOR, form, "above")
        print(f"# {case}: s50 = {lim.s50:.4g} (dof {lim.dof}, lambda50 {detection_noncentrality(lim.dof):.2f}"
              f"{'' if lim.reached else ', not reached'}); the 'above' strength {above:.4g} = {above / lim.s50:.3g} x s50 "
              f"(lambda {lim.noncentrality_of(above):.3g})", flush=True)
        out[case] = [(k, k * lim.s50) for k in multiples]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--noise-models", nargs="+", default=None)
    ap.add_argument("--frf-noise", type=float, default=0.01)
    ap.add_argument("--scatter", type=float, default=0.003)
    ap.add_argument("--stations", type=int, default=13)
    ap.add_argument("--fit-only", nargs="*", default=[], help="noise models for which diagnose is not run")
    ap.add_argument("--cause-seeds", type=int, default=None, help="seeds per case with a hidden cause (default --seeds)")
    ap.add_argument("--rows", type=Path, default=None, help="also write each seed's row here as a JSON line")
    ap.add_argument("--no-heldout", action="store_true",
                    help="diagnose --no-heldout (the held-out errors do not enter the verdict or the causes)")
    ap.add_argument("--summarise", type=Path, default=None, metavar="ROWS",
                    help="print the summary of a --rows file of an earlier run, and run nothing")
    ap.add_argument("--shapes", action="store_true", help="fit and diagnose with the identified shapes")
    ap.add_argument("--shape-repeatability-pct", type=float, default=None, metavar="P",
                    help="with --shapes: fit and diagnose --shape-repeatability-pct P (default: the commands' own)")
    ap.add_argument("--subprocess", action="store_true", help="each command a real rotor-id process")
    ap.add_argument("--limit-multiples", type=float, nargs="+", default=None,
                    help="the hidden causes at these multiples of their 50 %% power limit (module docstring)")
    a = ap.parse_args()
    if a.summarise is not None:
        summarise([json.loads(line) for line in a.summarise.read_text().splitlines() if line.strip()])
        return
    models = a.noise_models or [None]
    n_cause = a.seeds if a.cause_seeds is None else a.cause_seeds
    # seed-major within the clean case, then within the cases with a cause: a run stopped early is balanced
    strengths = _limit_strengths(a.cases, a.limit_multiples, a.shapes)
    jobs = [Job(case, seed, a.frf_noise, a.scatter, a.stations, nm, a.shapes, a.subprocess, nm in a.fit_only, a.no_heldout,
                a.shape_repeatability_pct, s, k)
            for group in ([c for c in a.cases if CASES[c][0] is None], [c for c in a.cases if CASES[c][0] is not None])
            for seed in range(a.first_seed, a.first_seed + (a.seeds if group and CASES[group[0]][0] is None else n_cause))
            for case in group for k, s in strengths.get(case, [(None, None)]) for nm in models]
    print(f"{ROTOR}, truth Kc = {dc.KC_TRUE:.3g} N/m; FRF noise {a.frf_noise:.1%}, test-to-test scatter {a.scatter:.1%} "
          f"(neither stated in any file); {a.stations} stations; shapes {'used' if a.shapes else 'not used'}"
          f"{'' if a.shape_repeatability_pct is None else f' (--shape-repeatability-pct {a.shape_repeatability_pct:g})'}; "
          f"{a.seeds} seeds per clean case, {n_cause} per case with a cause; diagnose skipped for {a.fit_only or 'none'}; "
          f"diagnose {'--no-heldout' if a.no_heldout else 'with its held-out errors (the default)'}; "
          f"{len(jobs)} chains on {a.workers} workers, load {os.getloadavg()[0]:.1f} at the start", flush=True)
    t0 = time.perf_counter()
    rows = map_cases(run_one, jobs, workers=a.workers)
    if a.rows is not None:
        a.rows.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"{time.perf_counter() - t0:.0f} s on {a.workers} workers, load {os.getloadavg()[0]:.1f} at the end")
    summarise(rows)


if __name__ == "__main__":
    main()
