"""Benchmark (not a test): what the ceiling probability adds to ``rotor-id fit`` as the user runs it.

For a few bundled rotors (paper Table 3 data, ``--model branched``, default options), ``rotor-id fit`` runs
in this process (``rotor_id.cli.main``, its output discarded) on a copy of the rotor file with an
``[uncertainty]`` table appended (:data:`TABLE`: four tolerances), and the ceiling probability the CLI
computes (:func:`~rotor_id.modal.ceiling_prior.file_ceiling_probability`, default draws, the same inputs)
is timed on its own right after: its share of the CLI's time is the added time (the table also adds the
error budget's geometry part, two model builds per path, which is not the ceiling's). Medians of
``--repeats``; the file as bundled (no table: the nominal ceiling only) for reference. The load average
is printed before and after: the machine may be shared.

Run: ``python benchmarks/bench_fit_ceiling.py [--repeats 3] [--rotors 225IIP 560IIP]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import tempfile
import time
from pathlib import Path

from rotor_id.cli import main
from rotor_id.fit.noise import standard_uncertainty_hz
from rotor_id.io import load_modes, load_rotor
from rotor_id.modal.ceiling_prior import N_FILE_CEILING_DRAWS, file_ceiling_probability
from rotor_id.paper.tables import modes_table3_path, rotor_file_stem, rotors_dir

#: Tolerances appended to each rotor file: diameters to 0.1 mm, the core's mass to 2 %, the steel modulus to 2 %.
TABLE = """
[uncertainty]
"shaft.segments.1.outer_diameter_m" = 1.0e-4
"shaft.segments.2.outer_diameter_m" = 1.0e-4
"core.mass_kg" = {core_sd}
"shaft.material.youngs_modulus_pa" = 4.1e9
"""


def _with_table(name: str, tmp: Path) -> Path:
    src = rotors_dir() / f"{rotor_file_stem(name)}.toml"
    text = src.read_text(encoding="utf-8")
    mass = float(next(line for line in text.splitlines() if line.startswith("mass_kg")).split("=")[1])
    out = tmp / src.name
    out.write_text(text + TABLE.format(core_sd=0.02 * mass), encoding="utf-8")
    return out


def _run(rotor: Path) -> float:
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(["fit", str(rotor), str(modes_table3_path()), "--model", "branched"])
    if code != 0:
        raise SystemExit(f"rotor-id fit {rotor} exited {code}")
    return time.perf_counter() - t0


def _ceiling_alone(rotor: Path, name: str) -> float:
    r = load_rotor(rotor)
    m = load_modes(modes_table3_path(), rotor=name)[name]
    t0 = time.perf_counter()
    file_ceiling_probability(r, m.frequencies_hz, standard_uncertainty_hz(m.frequencies_hz, m.std_hz))
    return time.perf_counter() - t0


def main_bench() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rotors", nargs="+", default=["225IIP", "355IIP(A)", "560IIP"])
    args = ap.parse_args()
    print(f"load before: {os.getloadavg()}; default draws {N_FILE_CEILING_DRAWS}")
    print(f"{'rotor':<10} {'fit, table s':>12} {'ceiling s':>9} {'share':>6} {'fit, no table s':>15}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.rotors:
            table = _with_table(name, Path(tmp))
            plain = rotors_dir() / f"{rotor_file_stem(name)}.toml"
            _run(plain)  # warm-up: imports and caches once
            cli, alone, without = [], [], []
            for _ in range(args.repeats):
                cli.append(_run(table))
                alone.append(_ceiling_alone(table, name))
                without.append(_run(plain))
            a, c, b = statistics.median(cli), statistics.median(alone), statistics.median(without)
            print(f"{name:<10} {a:12.2f} {c:9.2f} {c / a:6.2f} {b:15.2f}")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main_bench()
