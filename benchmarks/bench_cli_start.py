"""Benchmark (not a test): what a command costs as a user runs it, this tree against another, in one run.

Each case is one subprocess ``python -m rotor_id.cli ...`` with its default options, timed from start
to exit (interpreter start, imports, the work, the report), in the folder holding ``measurements/``:
the README's ``fit``, ``calibrate`` and ``calibrate --hierarchical`` + ``predict`` blocks,
notebooks/plan_a_test.ipynb's ``plan``, ``modes`` (what tests/test_cli_pipe.py starts 15 times) and
``--help`` (the interpreter and the parser alone). With ``--before SRC`` (the ``src`` folder of another
version, e.g. ``git archive main src | tar -x -C /tmp/main``, with ``measurements/`` beside it: a link to
this clone's will do) every case also runs on that version, the two alternating round by round so that both see the same load. Printed per case: the
median wall and CPU seconds (user + system of the process and its children: the load inflates it
least) of each tree, their ratios, and the load average at start and end.

Run: ``python benchmarks/bench_cli_start.py [--before /tmp/main/src] [--rounds 5] [--cases NAME ...]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_diagnose_cli import _children_cpu_s  # noqa: E402

ROTORS = "measurements/rotors"


def cases(work: Path) -> dict[str, list[str]]:
    """The command lines by name; ``work``: a folder for the hierarchical calibration's file (``predict`` reads it)."""
    cal = str(work / "cal.json")
    return {
        "fit (README)": ["fit", f"{ROTORS}/225IIP.toml", "measurements/modes_table3.csv", "--model", "unbranched"],
        "calibrate (README)": ["calibrate", *(f"{ROTORS}/{r}.toml" for r in ("225IIP", "355IIP_A", "560IIP")),
                               "--modes", "measurements/modes_table3.csv", "--model", "unbranched"],
        "calibrate --hierarchical (README)": [
            "calibrate", *(f"{ROTORS}/{r}.toml" for r in ("225IIP", "250IVP", "355IIP_A")), "--modes",
            "measurements/modes_table3.csv", "--model", "branched", "--hierarchical", "--out", cal],
        "predict (README)": ["predict", f"{ROTORS}/355IIP_B.toml", "--calibration", cal],
        "plan (notebook)": ["plan", f"{ROTORS}/225IIP.toml", "--model", "branched", "--stations", "6", "--json"],
        "modes --model shaft": ["modes", f"{ROTORS}/225IIP.toml", "--model", "shaft"],
        "help": ["--help"],
    }


CASES = tuple(cases(Path(".")))


def run_once(argv: list[str], src: Path) -> tuple[float, float, str]:
    """(wall seconds, CPU seconds, stdout) of one ``rotor-id ARGV`` on the package at ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src), "PYTHONWARNINGS": ""}
    cpu0, t0 = _children_cpu_s(), time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "rotor_id.cli", *argv], cwd=ROOT, env=env, capture_output=True,
                          text=True, stdin=subprocess.DEVNULL)
    wall, cpu = time.perf_counter() - t0, _children_cpu_s() - cpu0
    if done.returncode:
        raise SystemExit(f"rotor-id {' '.join(argv)} on {src}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return wall, cpu, done.stdout


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--before", type=Path, help="another version's src folder to time against")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), metavar="NAME",
                   help=f"the cases to run (default: all): {', '.join(repr(c) for c in CASES)}")
    args = p.parse_args()
    trees = {"this": ROOT / "src", **({"before": args.before.resolve()} if args.before else {})}
    print(f"load average at start {os.getloadavg()}")
    work = Path(tempfile.mkdtemp(prefix="bench_cli_start."))
    argvs = cases(work)
    for name in sorted(args.cases, key=CASES.index):  # predict after the calibration that writes its file
        argv = argvs[name]
        times: dict[str, list[tuple[float, float]]] = {t: [] for t in trees}
        outputs: dict[str, set[str]] = {t: set() for t in trees}
        for _ in range(args.rounds):
            for tree, src in trees.items():
                wall, cpu, out = run_once(argv, src)
                times[tree].append((wall, cpu))
                outputs[tree].add(out)
        med = {t: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for t, v in times.items()}
        line = "  ".join(f"{t}: wall {w:5.2f} s, CPU {c:5.2f} s" for t, (w, c) in med.items())
        if "before" in med:
            (w1, c1), (w0, c0) = med["this"], med["before"]
            same = "same" if outputs["this"] == outputs["before"] else "DIFFERENT"
            line += f"  ratio this/before: wall {w1 / w0:.2f}, CPU {c1 / c0:.2f}; stdout {same}"
        print(f"{name:34s} {line}")
    shutil.rmtree(work)
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
