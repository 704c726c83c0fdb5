"""Hit rate against strength (0.5x-10x the detection limit) and false alarms under the correct and misspecified nulls.

Truths: the exact reference (tests/diagnosis_cases.py: branched core, Kc = 3e10 N/m, each hidden
mechanism in the reference's own terms, :mod:`rotor_id.reference.mechanisms`), 4 frequencies with
noise 0.3 % f (stated as ``std_hz``) and, by default, shapes at 9 stations with noise 0.02 (stated
as ``amplitude_std``). Every case is diagnosed as ``rotor-id diagnose`` does by default
(:mod:`rotor_id.cli.diagnose`): the error budget at the base fit (``rotor_id.fit.budgeted``) as
every fit's sigma, then :func:`rotor_id.discrepancy.diagnose` with every candidate. The held-out
folds are skipped: they do not enter the verdict or the causes (``diagnose`` computes them after
the selection), only the reported held-out errors.

**Detection limit** (:mod:`rotor_id.discrepancy.statistics`): per rotor and mechanism the strength
``s50`` at which the noise test has 50 % power, ``lambda(s50) = detection_noncentrality(dof)``,
with ``lambda(s)`` the base fit's chi-square on the noise-free truth data, sigma the budget of the
noise-free clean truth (held fixed along ``s``). "power (theory)" is
``noise_test_power(lambda(k s50), dof)``; "flagged" the measured share of seeds whose verdict is
``discrepancy``; "named" the share whose causes contain the expected mechanism.

**False alarms** on clean truths (share of seeds not ``consistent``), under:

- ``correct``: the truth is the model's form, the noise as stated;
- ``cowper_truth``: the truth's shear coefficients by Cowper (1966), the model's by Hutchinson (2001);
- ``geometry_in_tol``: the rotor file carries :data:`TOLERANCES` as its ``[uncertainty]`` table and the
  truth's drawing is drawn from it (each path normal with its stated sd, per seed);
- ``estimated_sigma``: the shapes without ``amplitude_std`` (the diagnosis estimates it);
- ``std_half``: ``std_hz`` stated as half the real scatter (0.15 % f stated, 0.3 % f real).

The false alarms are printed first (one line per null), then one line per mechanism and strength
as each ends (flush), so a run stopped early keeps what it did; every rate with its Clopper-Pearson
95 % interval. ``--workers N`` spreads each line's seeds over N processes (:mod:`rotor_id.parallel`).

Run: ``PYTHONPATH=src nice -n 10 python benchmarks/bench_detection_power.py --quick`` (one rotor,
5 strengths, 4 seeds per point, 10 per null); without ``--quick``: two rotors, 8 strengths, 20 and
40 seeds; ``--seeds``, ``--null-seeds``, ``--multiples``, ``--first-seed``, ``--workers`` change them;
``--forms`` and ``--nulls`` choose a part (``--forms`` also takes the drawing's geometry errors,
:data:`GEOMETRY`; ``--tolerance-table`` reads their rotor with :func:`tolerances` as its table, so that
the tolerance rules of :mod:`rotor_id.discrepancy.tolerance` act on them and their ``s50`` is under
the budget with its geometry part). Measured: ``--rotors 225IIP --seeds 10 --null-seeds 20
--multiples 0.5 1 2 5 10 --workers 2`` (five mechanisms, 21 points, five nulls) took 749 s on 2
cores, load average 8.7 at the start and 3.9 at the end (docs/detection_limit.md); before the
workers, ``--quick --seeds 3 --null-seeds 6`` took 614 s in this process for three mechanisms and
the five nulls, loaded 10 deep.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import warnings
import zlib
from dataclasses import dataclass
from typing import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import diagnosis_cases as dc  # noqa: E402

from rotor_id.discrepancy import diagnose  # noqa: E402
from rotor_id.errors import InputError  # noqa: E402
from rotor_id.fleet.scores import clopper_pearson  # noqa: E402
from rotor_id.parallel import executor_scope, map_cases  # noqa: E402
from rotor_id.discrepancy.statistics import (detection_noncentrality, detection_strength,  # noqa: E402
                                             noise_test_power)
from rotor_id.fit.budgeted import fit_rotor, with_sigma  # noqa: E402
from rotor_id.models import build_model  # noqa: E402
from rotor_id.reference import from_rotor  # noqa: E402
from rotor_id.value_paths import get_value, replace_value  # noqa: E402

#: Truth form -> the mechanism's name in the tables (expected cause: tests/diagnosis_cases.py FORMS).
MECHANISMS = {"end_body_left": "end mass", "core_mass": "core mass", "loose_middle": "contact loss",
              "core_shear": "core shear", "shaft_modulus": "shaft modulus"}
#: Geometry errors of the drawing (``--forms`` may name them; with ``--tolerance-table`` the rotor is read
#: with :func:`tolerances` as its ``[uncertainty]`` table, so the tolerance rules act on them).
GEOMETRY = {"shaft_diameter_left": "shaft diam. L", "core_position": "core position", "core_length": "core length",
            "ring_mass": "ring mass"}
NAMES = {**MECHANISMS, **GEOMETRY}
MULTIPLES_QUICK = (0.5, 1.0, 2.0, 5.0, 10.0)
MULTIPLES_FULL = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0)
NULLS = ("correct", "cowper_truth", "geometry_in_tol", "estimated_sigma", "std_half")


def tolerances(rot) -> dict[str, float]:
    """The ``[uncertainty]`` table of the ``geometry_in_tol`` null (standard uncertainties, SI): every shaft
    segment's outer diameter 0.05 mm (an IT6-IT7 turned diameter read as 1 sigma), the core's
    length 0.5 mm and mass 1 %, each ring's mass 2 %. A choice for this benchmark, stated here."""
    out = {f"shaft.segments.{i + 1}.outer_diameter_m": 0.05e-3 for i in range(len(rot.segments))}
    if rot.core is not None:
        out["core.length_m"] = 0.5e-3
        out["core.mass_kg"] = 0.01 * rot.core.mass_kg
    for side in ("left", "right"):
        try:
            out[f"rings.{side}.mass_kg"] = 0.02 * get_value(rot, f"rings.{side}.mass_kg")
        except InputError:  # no ring on that side
            pass
    return out


def _seed(*parts) -> int:
    return zlib.crc32("/".join(map(str, parts)).encode())


def user_diagnosis(rot, measured, shapes):
    """What ``rotor-id diagnose`` (its defaults, without the held-out errors) decides on these data: the
    budget computed by ``diagnose`` itself (so the tolerance test knows the budget's geometry part)."""
    return diagnose(rot, measured, "branched", shapes=shapes, heldout=False, noise_model="budget")


@dataclass(frozen=True)
class Limit:
    """A mechanism's detection limit on one rotor: ``s50``, the dof of the noise test, ``reached``."""

    rotor: str
    form: str
    s50: float
    dof: int
    reached: bool
    noncentrality_of: Callable[[float], float]


def detection_limit(rot, form: str, shapes: bool, read=None, stated_std: float | None = None) -> Limit:
    """``s50`` with the budget of the noise-free clean truth as sigma (module docstring); ``read``: the rotor
    as the diagnosis reads it (default ``rot``; with a tolerance table its budget has a geometry part);
    ``stated_std``: the ``std_hz`` the data state, x f (default ``dc.NOISE``; the budget's measurement part)."""
    read = rot if read is None else read
    clean_modes, clean_shapes = dc.truth_data(rot, dc.truth(rot), seed=None, noise=False, shapes=shapes)
    if stated_std is not None:
        clean_modes = with_sigma(clean_modes, stated_std * np.asarray(clean_modes.frequencies_hz))
    sigma = fit_rotor(build_model(read, "branched"), clean_modes, clean_shapes, per_mode=False).error_budget.total_hz
    box: dict[str, int] = {}
    seen: dict[float, float] = {}

    def lam(s: float) -> float:
        if s in seen:
            return seen[s]
        modes, sh = dc.truth_data(rot, dc.truth(rot, ((form, s),)), seed=None, noise=False, shapes=shapes)
        d = diagnose(read, with_sigma(modes, sigma), "branched", shapes=sh, candidates=(), heldout=False,
                     noise_model="measured")
        box["dof"] = int(d.base.dof)
        seen[s] = float(d.base.chi2)
        return seen[s]

    f = dc.FORMS[form]
    lam(0.02 * f.max_strength)
    s50, _, ok = detection_strength(lam, box["dof"], start=0.02 * f.max_strength, max_strength=f.max_strength)
    return Limit(rot.name, form, s50, box["dof"], ok, lam)


def with_table(rot):
    """``rot`` read with :func:`tolerances` as its ``[uncertainty]`` table."""
    return dataclasses.replace(rot, uncertainty=tuple(tolerances(rot).items()))


def null_case(rot, null: str, i: int, shapes: bool):
    """(rotor as the diagnosis reads it, measured, shapes) of one clean truth under ``null``."""
    seed = _seed(rot.name, null, i)
    read, ref = rot, dc.truth(rot)
    if null == "cowper_truth":
        ref = from_rotor(rot, "branched", dc.KC_TRUE, shear_formula="cowper")
    elif null == "geometry_in_tol":
        table = tolerances(rot)
        read = with_table(rot)
        rng, drawn = np.random.default_rng(seed), rot
        for path, sd in table.items():
            drawn = replace_value(drawn, path, get_value(drawn, path) + sd * rng.standard_normal())
        ref = from_rotor(drawn, "branched", dc.KC_TRUE)
    modes, sh = dc.truth_data(rot, ref, seed=seed, shapes=shapes)
    if null == "estimated_sigma" and sh is not None:
        sh = dataclasses.replace(sh, amplitude_std=None)
    if null == "std_half":
        modes = dataclasses.replace(modes, std_hz=0.5 * modes.std_hz)
    return read, modes, sh


@dataclass(frozen=True)
class HitCase:
    """One seed of one mechanism at strength ``strength`` on rotor ``rotor`` (plain data for a worker)."""

    rotor: str
    form: str
    k: float
    strength: float
    index: int
    shapes: bool
    table: bool = False


@dataclass(frozen=True)
class NullCase:
    """One clean seed under the null ``null`` on rotor ``rotor``."""

    rotor: str
    null: str
    index: int
    shapes: bool


@dataclass(frozen=True)
class LimitRow:
    """A mechanism's ``s50``, the noise test's dof, ``reached``, and the theory's power at each ``k x s50``
    (``None`` where that strength exceeds the form's ``max_strength``)."""

    rotor: str
    form: str
    s50: float
    dof: int
    reached: bool
    power: tuple[tuple[float, float | None], ...]


def limit_row(item: tuple[str, str, bool, tuple[float, ...], bool]) -> LimitRow:
    """:func:`detection_limit` of ``(rotor, form, shapes, multiples, table)`` and the theory's power along the multiples."""
    warnings.simplefilter("ignore")
    name, form, shapes, multiples, table = item
    rot = dc.rotor(name)
    lim = detection_limit(rot, form, shapes, with_table(rot) if table else None)
    power = tuple((k, None if k * lim.s50 > dc.FORMS[form].max_strength
                   else float(noise_test_power(max(lim.noncentrality_of(k * lim.s50), 0.0), lim.dof))) for k in multiples)
    return LimitRow(name, form, lim.s50, lim.dof, lim.reached, power)


def hit_case(c: HitCase) -> tuple[str, tuple[str, ...], str | None]:
    """(verdict, causes, closest) of one seed at ``c.strength``."""
    warnings.simplefilter("ignore")
    rot = dc.rotor(c.rotor)
    modes, sh = dc.truth_data(rot, dc.truth(rot, ((c.form, c.strength),)), seed=_seed(c.rotor, c.form, c.k, c.index),
                              shapes=c.shapes)
    d = user_diagnosis(with_table(rot) if c.table else rot, modes, sh)
    return d.verdict, tuple(d.causes), d.closest


def null_run(c: NullCase) -> tuple[str, tuple[str, ...]]:
    """(verdict, causes) of one clean seed under ``c.null``."""
    warnings.simplefilter("ignore")
    read, modes, sh = null_case(dc.rotor(c.rotor), c.null, c.index, c.shapes)
    d = user_diagnosis(read, modes, sh)
    return d.verdict, tuple(d.causes)


def _rate(k: int, n: int) -> str:
    lo, hi = clopper_pearson(k, n)
    return f"{k:2d}/{n:<2d} [{lo:4.2f}-{hi:4.2f}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one rotor, 5 strengths, 4 seeds per point, 10 clean seeds per null")
    ap.add_argument("--rotors", nargs="+")
    ap.add_argument("--seeds", type=int, help="seeds per strength (default 4 quick, 20 full)")
    ap.add_argument("--null-seeds", type=int, help="seeds per null (default 10 quick, 40 full)")
    ap.add_argument("--multiples", type=float, nargs="+", help="the k of k x s50 (default 5 quick, 8 full)")
    ap.add_argument("--first-seed", type=int, default=0,
                    help="the first seed index of every point and null (to add seeds to an earlier run's, disjoint)")
    ap.add_argument("--workers", type=int, default=1, help="processes for the seeds (default 1: this process)")
    ap.add_argument("--no-shapes", action="store_true", help="frequencies only")
    ap.add_argument("--forms", nargs="*", default=list(MECHANISMS), choices=list(NAMES), help="mechanisms (none: skip the hit rates)")
    ap.add_argument("--tolerance-table", action="store_true",
                    help="the hit cases' rotor read with the geometry null's [uncertainty] table (tolerances())")
    ap.add_argument("--nulls", nargs="*", default=list(NULLS), choices=list(NULLS), help="the false-alarm nulls (none: skip)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rotors = args.rotors or (["225IIP"] if args.quick else ["225IIP", "400IIP"])
    seeds = args.seeds or (4 if args.quick else 20)
    null_seeds = args.null_seeds or (10 if args.quick else 40)
    multiples = tuple(args.multiples or (MULTIPLES_QUICK if args.quick else MULTIPLES_FULL))
    shapes = not args.no_shapes
    t_start = time.perf_counter()
    print(f"# data: {dc.N_MODES} frequencies, noise {dc.NOISE:.1%} f stated as std_hz"
          + (f"; shapes at {dc.N_STATIONS} stations, noise {dc.SHAPE_NOISE} stated" if shapes else "; no shapes")
          + "; sigma = the error budget (CLI default); held-out folds skipped (no effect on the verdict); "
          + f"{args.workers} workers, load {os.getloadavg()[0]:.1f} at the start; seed indices from {args.first_seed}; "
          + "rates k/n [Clopper-Pearson 95 %]", flush=True)
    with executor_scope(workers=args.workers) as ex:
        for name in rotors:
            if args.nulls:
                print(f"\n## {name}: false alarms on clean truths (share not 'consistent'; {null_seeds} seeds; nominal 5 %)")
                print(f"{'null':18s} {'false alarms':>20s} {'named causes (count)':s}", flush=True)
            for null in args.nulls:
                t0 = time.perf_counter()
                out = map_cases(null_run, [NullCase(name, null, i, shapes)
                                           for i in range(args.first_seed, args.first_seed + null_seeds)], executor=ex)
                named: dict[str, int] = {}
                for verdict, causes in out:
                    if verdict != "consistent":
                        key = verdict + (": " + "+".join(causes) if causes else "")
                        named[key] = named.get(key, 0) + 1
                alarms = sum(named.values())
                text = ", ".join(f"{k} {v}" for k, v in sorted(named.items(), key=lambda kv: -kv[1])) or "-"
                print(f"{null:18s} {_rate(alarms, null_seeds):>20s} {text}   [{time.perf_counter() - t0:.0f} s]", flush=True)
            if not args.forms:
                continue
            t0 = time.perf_counter()
            limits = map_cases(limit_row, [(name, form, shapes, multiples, args.tolerance_table) for form in args.forms],
                               executor=ex)
            print(f"\n## {name}: hit rate against strength (k x s50, s50 = 50 % power of the noise test; "
                  f"{seeds} seeds per point; limits in {time.perf_counter() - t0:.0f} s)")
            print(f"{'mechanism':14s} {'s50':>10s} {'dof':>4s} {'lam50':>6s} {'k':>5s} {'power':>6s} "
                  f"{'flagged':>20s} {'named':>20s}  flagged but named otherwise", flush=True)
            for lim in limits:
                for k, power in lim.power:
                    head = (f"{NAMES[lim.form]:14s} {lim.s50:10.4g} {lim.dof:4d} {detection_noncentrality(lim.dof):6.2f} "
                            f"{k:5g}")
                    if power is None:
                        print(head + "  > max_strength", flush=True)
                        continue
                    t1 = time.perf_counter()
                    cases = [HitCase(name, lim.form, k, k * lim.s50, i, shapes, args.tolerance_table)
                             for i in range(args.first_seed, args.first_seed + seeds)]
                    out = map_cases(hit_case, cases, executor=ex)
                    cause = dc.FORMS[lim.form].cause
                    flagged = sum(v == "discrepancy" for v, _, _ in out)
                    hits = sum(cause in c for _, c, _ in out)
                    misses: dict[str, int] = {}
                    for v, c, closest in out:
                        if v == "discrepancy" and cause not in c:
                            key = "+".join(c) + (f" (closest {closest})" if closest else "")
                            misses[key] = misses.get(key, 0) + 1
                    print(head + f" {power:6.2f} {_rate(flagged, seeds):>20s} {_rate(hits, seeds):>20s}  "
                          + ("; ".join(f"{m} x{n}" for m, n in misses.items()) or "-")
                          + ("" if lim.reached else "  (s50 not reached: max_strength)")
                          + f"   [{time.perf_counter() - t1:.0f} s]", flush=True)
    print(f"\n# total {time.perf_counter() - t_start:.0f} s, load {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
