"""Benchmark (not a test): ``rotor-id diagnose`` as a user runs it, default options, one process per rotor.

Each case is one subprocess ``python -m rotor_id.cli diagnose ROTOR.toml MODES.csv [--shapes
SHAPES.csv]`` (the default: the nested held-out gain), timed from start to exit (interpreter start,
imports, reading, the diagnosis, the report). The cases:

- synthetic, exact reference truths of tests/diagnosis_cases.py (no FE code; frequencies 0.3 %
  noise given as ``std_hz``, shapes at 9 stations 2 % given as ``amplitude_std``), per rotor of
  ``--rotors``: clean data and one hidden mechanism at its "above" strength (a different form per
  rotor, :data:`HIDDEN`), each with and without shapes;
- the paper's nine bundled rotors with measurements/modes_table3.csv (frequencies only).

With ``--before SRC`` (the ``src`` folder of another version of the package, e.g. main's, exported
with ``git archive``) every case also runs on that version, the two alternating case by case so
that both see the same load; printed per case: both times and their ratio, whether the reports are
the same text, and the median and slowest of each with their ratios, with the load average at start
and end (the machine may be shared: absolute times are inflated by the load; the ratios, measured in
one run, are the figures to compare). Each case's CPU time (user + system of the process and its
workers) is printed too, with its ratios: the load inflates it least.

Run: ``python benchmarks/bench_diagnose_cli.py [--before /tmp/main/src] [--rotors ...] [--no-paper]
[--no-synthetic] [--show-diffs] [--bytecode-off]``. The commands run with the bytecode cache on, as a
user's Python has it (PYTHONDONTWRITEBYTECODE removed from their environment; one untimed start of each
version writes the cache); ``--bytecode-off`` keeps the environment's setting, as the runs before 22 Dec
2026 evening had it on this machine (every process then compiles the sources again, about 0.2 s).
"""

from __future__ import annotations

import argparse
import difflib
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

#: The hidden mechanism per rotor (its "above" strength in diagnosis_cases.STRENGTHS).
HIDDEN = {"225IIP": "end_body_left", "250IVP": "loose_ends", "400IIP": "core_shear", "560IIP": "shaft_diameter_right"}
PAPER_ROTORS = ("225IIP", "250IVP", "315IIP", "355IIP_A", "355IIP_B", "355IIP_C", "400IIP", "450IVP", "560IIP")
#: The medians and slowest the CLI default must reach (s per rotor, on 2 cores).
MEDIAN_TARGET_S, SLOWEST_TARGET_S = 2.0, 5.0


@dataclass(frozen=True)
class CliCase:
    """One command line: its name and the arguments after ``diagnose``."""

    name: str
    argv: tuple[str, ...]


def _write_modes(path: Path, m) -> None:
    rows = ["rotor,mode,frequency_hz,std_hz"]
    rows += [f"{m.rotor},{lab},{float(f)!r},{float(s)!r}" for lab, f, s in zip(m.labels, m.frequencies_hz, m.std_hz)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")


def _write_shapes(path: Path, rotor: str, s) -> None:
    rows = ["rotor,mode,position_m,amplitude,amplitude_std"]
    for lab, xs, amps, std in zip(s.labels, s.positions_m, s.amplitudes, s.amplitude_std):
        rows += [f"{rotor},{lab},{float(x)!r},{float(a)!r},{float(e)!r}" for x, a, e in zip(xs, amps, std)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")


def synthetic_cases(folder: Path, rotors) -> list[CliCase]:
    """Clean and one hidden mechanism per rotor, with and without shapes, written as CSV files in ``folder``."""
    import diagnosis_cases as dc

    out = []
    for name in rotors:
        rot = dc.rotor(name)
        rotor_file = str(ROOT / "measurements" / "rotors" / f"{name}.toml")
        cases = [c for c in dc.make_cases(rotors=[name], shapes=True, n_clean=1)
                 if c.category == "clean" or (c.forms and c.forms[0][0] == HIDDEN[name] and c.magnitude == "above"
                                              and len(c.forms) == 1 and c.spurious_label is None)]
        for c in cases:
            tag = f"{name}_{c.category if c.category == 'clean' else HIDDEN[name]}"
            modes, shapes = folder / f"{tag}_modes.csv", folder / f"{tag}_shapes.csv"
            _write_modes(modes, c.measured)
            _write_shapes(shapes, rot.name, c.shapes)
            out.append(CliCase(f"{tag}", (rotor_file, str(modes))))
            out.append(CliCase(f"{tag}+shapes", (rotor_file, str(modes), "--shapes", str(shapes))))
    return out


def paper_cases() -> list[CliCase]:
    modes = str(ROOT / "measurements" / "modes_table3.csv")
    return [CliCase(f"paper {n}", (str(ROOT / "measurements" / "rotors" / f"{n}.toml"), modes)) for n in PAPER_ROTORS]


def _children_cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _env(src: Path, bytecode: bool) -> dict[str, str]:
    """The subprocesses' environment: ``src`` first on the path and, as a user's Python has it, the bytecode
    cache on (this machine's environment sets PYTHONDONTWRITEBYTECODE, which costs every process about
    0.2 s of compiling the package again: 0.78-0.88 s against 0.97-1.13 s to import the diagnosis, measured);
    ``bytecode=False`` keeps the environment's setting (``--bytecode-off``)."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def run_cli(case: CliCase, src: Path, extra: tuple[str, ...] = (), bytecode: bool = True) -> tuple[float, str, int, float]:
    """(seconds, stdout, exit code, CPU seconds) of one diagnose subprocess on the package at ``src``
    (``extra``: more options); the CPU (user + system, the process and its workers) is what the load
    inflates least."""
    env = _env(src, bytecode)
    cpu0, t0 = _children_cpu_s(), time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "rotor_id.cli", "diagnose", *case.argv, *extra], env=env,
                          capture_output=True, text=True)
    seconds, cpu = time.perf_counter() - t0, _children_cpu_s() - cpu0
    if done.returncode:
        print(f"    {case.name} on {src}: exit {done.returncode}: {done.stderr.strip().splitlines()[-1:]}")
    return seconds, done.stdout, done.returncode, cpu


def start_cost(src: Path, bytecode: bool = True) -> float:
    """Seconds to start the interpreter and import the diagnosis (what one more process costs), after one
    untimed start (which writes the bytecode cache where it is on, as a user's first run does)."""
    env = _env(src, bytecode)
    command = [sys.executable, "-c", "import rotor_id.cli.diagnose, rotor_id.discrepancy.diagnose"]
    subprocess.run(command, env=env, check=True)
    t0 = time.perf_counter()
    subprocess.run(command, env=env, check=True)
    return time.perf_counter() - t0


def _summary(label: str, ts: list[float]) -> str:
    return f"{label:7s} median {statistics.median(ts):6.2f} s  slowest {max(ts):6.2f} s  (n={len(ts)})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, help="the src folder of the version to compare with")
    ap.add_argument("--rotors", nargs="+", default=list(HIDDEN), choices=list(HIDDEN))
    ap.add_argument("--no-paper", action="store_true", help="leave out the paper's nine rotors")
    ap.add_argument("--no-synthetic", action="store_true", help="leave out the synthetic cases")
    ap.add_argument("--show-diffs", action="store_true", help="print the lines where the two reports differ")
    ap.add_argument("--variant", type=str.split, metavar="'OPTIONS'", default=(),
                    help="also run this version with these options (quoted, e.g. '--workers 1'), as 'variant'")
    ap.add_argument("--bytecode-off", action="store_true",
                    help="keep the environment's PYTHONDONTWRITEBYTECODE (every process compiles the sources again)")
    args = ap.parse_args()
    after_src = ROOT / "src"
    with tempfile.TemporaryDirectory() as tmp:
        cases = ([] if args.no_synthetic else synthetic_cases(Path(tmp), args.rotors)) + ([] if args.no_paper else paper_cases())
        load0 = os.getloadavg()
        versions = [("before", args.before, ()), ("after", after_src, ())] if args.before else [("after", after_src, ())]
        if args.variant:
            versions.append(("variant", after_src, tuple(args.variant)))
        starts = {label: start_cost(src, not args.bytecode_off) for label, src, _ in versions if label != "variant"}
        print(f"rotor-id diagnose (CLI default) on {len(cases)} cases; load average at start "
              f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}; {os.cpu_count()} cores; bytecode cache "
              + ("off (--bytecode-off)" if args.bytecode_off else "on")
              + (f"; variant: after with {' '.join(args.variant)}" if args.variant else ""))
        print("process start + import of the diagnosis: " + ", ".join(f"{k} {v:.2f} s" for k, v in starts.items()))
        times: dict[str, list[float]] = {label: [] for label, _, _ in versions}
        cpus: dict[str, list[float]] = {label: [] for label, _, _ in versions}
        differing = []
        for case in cases:
            got = {label: run_cli(case, src, extra, not args.bytecode_off) for label, src, extra in versions}
            line = f"  {case.name:34s}"
            for label, (t, _, code, cpu) in got.items():
                times[label].append(t)
                cpus[label].append(cpu)
                line += f" {label} {t:6.2f} s (cpu {cpu:5.2f})" + (f" (exit {code})" if code else "")
            if args.before:
                (tb, ob, _, cb), (ta, oa, _, ca) = got["before"], got["after"]
                same = ob == oa
                line += f"  after/before {ta / tb:5.2f} (cpu {ca / cb:4.2f})  report {'same' if same else 'DIFFERS'}"
                if not same:
                    differing.append((case.name, ob, oa))
            if args.variant:
                line += f"  variant/after {got['variant'][0] / got['after'][0]:5.2f}" + (
                    "" if got["variant"][1] == got["after"][1] else " (variant's report DIFFERS)")
            print(line, flush=True)
        load1 = os.getloadavg()
        print(f"\nload average at end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} (times inflated by the load; "
              "compare the ratios)")
        for label, ts in times.items():
            print(_summary(label, ts) + f"; CPU median {statistics.median(cpus[label]):6.2f} s, most {max(cpus[label]):6.2f} s")
        if args.before:
            for what, series in (("wall", times), ("CPU", cpus)):
                b, a = series["before"], series["after"]
                print(f"ratios after/before ({what}): median {statistics.median(a) / statistics.median(b):.2f}, slowest "
                      f"{max(a) / max(b):.2f}, per case median {statistics.median(x / y for x, y in zip(a, b)):.2f}")
            print(f"reports differing: {len(differing)} of {len(cases)}" + (": " + ", ".join(n for n, _, _ in differing)
                                                                          if differing else ""))
            if args.show_diffs:
                for name, ob, oa in differing:
                    print(f"--- {name}")
                    for d in difflib.unified_diff(ob.splitlines(), oa.splitlines(), "before", "after", lineterm="", n=0):
                        print("   " + d)
        if args.variant:
            v, a = times["variant"], times["after"]
            print(f"ratios variant/after: median {statistics.median(v) / statistics.median(a):.2f}, slowest "
                  f"{max(v) / max(a):.2f}, per case median {statistics.median(x / y for x, y in zip(v, a)):.2f}")
        a = times["after"]
        print(f"targets (2 cores): median <= {MEDIAN_TARGET_S:g} s: {statistics.median(a):.2f}; slowest <= "
              f"{SLOWEST_TARGET_S:g} s: {max(a):.2f} (after, under the load above)")


if __name__ == "__main__":
    main()
