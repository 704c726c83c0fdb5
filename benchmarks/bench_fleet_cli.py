"""Benchmark (not a test): the README's ``rotor-id calibrate --hierarchical`` block as a user runs it, against another revision.

The command (three bundled reconstructions, the branched model, default options: Laplace with leave one rotor
out and the baselines) runs as a subprocess, imports included, once per revision per repeat, the revisions
alternating so both see the same load. ``--against DIR`` is another revision's checkout or export (its
``src/`` is put first on the path, e.g. ``git archive <rev> | tar -x -C DIR``); the ratio of the medians
is printed, and the largest relative change of every number in the two ``cal.json`` files, with the
largest change of the posterior mode in posterior sds (what a change at the optimiser's tolerance moves).

Run: ``python benchmarks/bench_fleet_cli.py [--against DIR] [--repeat 3]``. The load average is printed
before and after each run: timings under load are not final, their ratio is the figure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROTORS = ("225IIP", "250IVP", "355IIP_A")


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def run_block(src: Path, out: Path) -> float:
    """Wall time (s) of the README's calibrate command with ``src`` first on the path; the calibration to ``out``."""
    rotors = [str(ROOT / "measurements" / "rotors" / f"{r}.toml") for r in ROTORS]
    cmd = [sys.executable, "-m", "rotor_id.cli", "calibrate", *rotors, "--modes", str(ROOT / "measurements" / "modes_table3.csv"),
           "--model", "branched", "--hierarchical", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(src)}
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def _numbers(a, b, path: str, out: list) -> None:
    """(relative change, path) of every number in two JSON trees of the same shape; a changed non-number is inf."""
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append((math.inf, f"{path}.{k} (in one only)"))
            else:
                _numbers(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _numbers(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        out.append((0.0 if a == b else abs(a - b) / max(abs(a), abs(b)), path))
    elif a != b:
        out.append((math.inf, path))


def compare(a: dict, b: dict) -> None:
    """Print the largest relative changes between two calibrations, and the mode's change in posterior sds."""
    rows: list = []
    _numbers(a, b, "", rows)
    rows.sort(key=lambda r: -r[0])
    print(f"  {sum(r[0] > 0 for r in rows)} of {len(rows)} numbers changed; largest relative changes:")
    for d, p in rows[:5]:
        print(f"    {d:.3g}  {p}")
    sections: dict = {}
    for d, p in rows:
        key = p.split(".")[1].split("[")[0]
        sections[key] = max(sections.get(key, 0.0), d)
    print("  largest per section: " + ", ".join(f"{k} {v:.2g}" for k, v in sections.items()))
    ma, mb, cov = a["posterior"]["mode"], b["posterior"]["mode"], a["posterior"]["covariance"]
    moved = max(abs(x - y) / math.sqrt(cov[k][k]) for k, (x, y) in enumerate(zip(ma, mb)))
    print(f"  posterior mode moved by at most {moved:.2g} posterior sd")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, help="another revision's tree (its src/ first on the path)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    trees = {"this": ROOT / "src"}
    if args.against is not None:
        trees["against"] = args.against.resolve() / "src"
    times: dict = {k: [] for k in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for name, src in trees.items():
                before = load()
                dt = run_block(src, Path(tmp) / f"{name}.json")
                times[name].append(dt)
                print(f"[{before} -> {load()}] {name}: calibrate --hierarchical (README block) {dt:.2f} s", flush=True)
        med = {k: statistics.median(v) for k, v in times.items()}
        print("median: " + ", ".join(f"{k} {v:.2f} s" for k, v in med.items()))
        if "against" in med:
            print(f"ratio this / against: {med['this'] / med['against']:.2f}")
            compare(json.loads((Path(tmp) / "against.json").read_text()), json.loads((Path(tmp) / "this.json").read_text()))


if __name__ == "__main__":
    main()
