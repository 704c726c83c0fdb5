"""Benchmark (not a test): cost of the foundation operations on the largest paper rotor.

For 560IIP (1890 kg, the heaviest of the nine reconstructed rotors), at the
default mesh, the median wall time of

- one model build (``build_model``: CasADi expressions and compiled functions),
- one eigen-solve (``solve_modes``, 4 elastic modes),
- one sensitivity evaluation (``frequency_sensitivities`` of those modes),

for each of the three parametrised core models, plus the model's DOF count and
the ratios of those times measured in the same run. Each operation is warmed
up once, then repeated (default 15 times).

Run from the repository root::

    python benchmarks/bench_foundation.py [--repeats 15] [--rotor measurements/rotors/560IIP.toml]

If the rotor file does not exist (the reconstructed rotors not yet
committed), a stand-in of the same size is built in memory and the output
says so.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import casadi
import numpy as np
import scipy

import rotor_id
from rotor_id.geometry import Core, Material, Ring, Rotor, ShaftSegment
from rotor_id.io import load_rotor
from rotor_id.modal import frequency_sensitivities, solve_modes
from rotor_id.models import build_model

MODELS = ("equivalent", "unbranched", "branched")
N_MODES = 4
DEFAULT_ROTOR = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "560IIP.toml"


def stand_in_560iip() -> Rotor:
    """A STAND-IN for 560IIP (not the reconstruction): 1890 kg, 3.24 m, core 1.0 m x 0.47 m."""
    steel = Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0)
    ring = dict(length_m=0.047, outer_diameter_m=0.450, inner_diameter_m=0.365, mass_kg=23.1, cg_offset_m=0.024)
    rotor = Rotor(
        name="560IIP-stand-in",
        material=steel,
        segments=(ShaftSegment(1.119, 0.195), ShaftSegment(1.005, 0.232), ShaftSegment(1.119, 0.195)),
        core=Core(start_m=1.119, length_m=1.005, outer_diameter_m=0.474, inner_diameter_m=0.232,
                  yoke_diameter_m=0.365, mass_kg=985.0),
        rings=(Ring(side="left", **ring), Ring(side="right", **ring)),
        note="stand-in for the benchmark, sized like the reconstructed 560IIP",
    )
    return rotor


def timings(func: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(median, min) wall time of ``func`` over ``repeats`` calls after one warm-up, s."""
    func()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times)


def load_average() -> str:
    try:
        return "load average (1 min) %.2f" % os.getloadavg()[0]
    except OSError:
        return "load average unavailable"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--rotor", type=Path, default=DEFAULT_ROTOR)
    args = parser.parse_args(argv)

    if args.rotor.exists():
        rotor = load_rotor(args.rotor)
        label = f"{rotor.name} from {args.rotor}"
    else:
        rotor = stand_in_560iip()
        label = f"{rotor.name} (STAND-IN built in memory: {args.rotor} does not exist)"

    print(f"rotor_id {rotor_id.__version__} | Python {platform.python_version()} | numpy {np.__version__} | "
          f"scipy {scipy.__version__} | casadi {casadi.__version__} | {platform.machine()}, {os.cpu_count()} CPUs")
    print(f"rotor: {label}, {rotor.total_mass_kg:.0f} kg, shaft {rotor.shaft_length_m:.3f} m; default mesh; "
          f"median of {args.repeats} repeats after one warm-up; {N_MODES} modes")
    print(f"before: {load_average()}")
    print()
    header = f"{'model':<11} {'n_dof':>5} {'build_ms':>9} {'eigen_ms':>9} {'sens_ms':>8} " \
             f"{'eigen/build':>11} {'sens/eigen':>10} {'sens/build':>10}  f1_Hz"
    print(header)
    minima = []
    for name in MODELS:
        model = build_model(rotor, name)
        modes = solve_modes(model, n_modes=N_MODES)
        t_build, m_build = timings(lambda: build_model(rotor, name), args.repeats)
        t_eigen, m_eigen = timings(lambda: solve_modes(model, n_modes=N_MODES), args.repeats)
        t_sens, m_sens = timings(lambda: frequency_sensitivities(modes), args.repeats)
        minima.append((name, m_build, m_eigen, m_sens))
        print(f"{name:<11} {model.n_dof:>5} {t_build * 1e3:>9.2f} {t_eigen * 1e3:>9.2f} {t_sens * 1e3:>8.3f} "
              f"{t_eigen / t_build:>11.3f} {t_sens / t_eigen:>10.3f} {t_sens / t_build:>10.4f}  "
              f"{modes.frequencies_hz[0]:.2f}")
    print()
    print("minimum over the repeats (less sensitive to other load on the machine):")
    for name, m_build, m_eigen, m_sens in minima:
        print(f"{name:<11} build {m_build * 1e3:8.2f} ms  eigen {m_eigen * 1e3:8.2f} ms  sens {m_sens * 1e3:7.3f} ms")
    print(f"after: {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
