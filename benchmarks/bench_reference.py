"""Benchmark (not a test): the exact reference solver's time for the first four modes.

For the largest bundled rotor (560IIP: the longest shaft, 3.24 m, and the
heaviest, 1890 kg), per core model at its default parameter, the median wall
time of ``solve_reference(from_rotor(rotor, model), 4)`` over several runs,
beside the median of one FE eigen-solve (``solve_modes`` of the model built
once at the default mesh) measured in the same run, and their ratio. The
issue's target is under 0.2 s per exact solve. The machine's load average is
printed: figures taken under load are not final.

Run from the repository root::

    python benchmarks/bench_reference.py [--repeats 9] [--rotor measurements/rotors/560IIP.toml]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from rotor_id.io import load_rotor
from rotor_id.modal import solve_modes
from rotor_id.models import build_model
from rotor_id.reference import REFERENCE_MODELS, from_rotor, solve_reference

TARGET_S = 0.2


def _median_s(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--rotor", default=str(Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "560IIP.toml"))
    args = parser.parse_args()
    rotor = load_rotor(args.rotor)
    print(f"rotor {rotor.name}: shaft {rotor.shaft_length_m:.3f} m, {rotor.total_mass_kg:.0f} kg; "
          f"median of {args.repeats} runs; load average {os.getloadavg()[0]:.2f} (OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')})")
    print(f"{'model':>11}  {'exact_s':>8}  {'fe_solve_s':>10}  {'exact/fe':>8}  {'members':>7}  target < {TARGET_S} s")
    worst = 0.0
    for model in REFERENCE_MODELS:
        ref = from_rotor(rotor, model)
        t_exact = _median_s(lambda: solve_reference(ref, 4), args.repeats)
        fe = build_model(rotor, model)
        t_fe = _median_s(lambda: solve_modes(fe, None, n_modes=4), args.repeats)
        members = sum(p.n_members for p in solve_reference(ref, 4).discretisation.pieces)
        worst = max(worst, t_exact)
        print(f"{model:>11}  {t_exact:8.4f}  {t_fe:10.4f}  {t_exact / t_fe:8.1f}  {members:7d}  {'ok' if t_exact < TARGET_S else 'SLOW'}")
    print(f"worst exact solve {worst:.4f} s ({'meets' if worst < TARGET_S else 'misses'} the {TARGET_S} s target); "
          f"load average now {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
