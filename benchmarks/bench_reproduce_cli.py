"""Benchmark (not a test): the README's main job, ``rotor-id reproduce``, as a user runs it, against another revision.

The command (default options: the nine reconstructions with the band's shaft layouts, on the default
pool of 2 processes) runs as a subprocess, imports included, in a folder holding the bundled
``measurements``, once per revision per repeat, the revisions alternating so that both see the same
load. Printed per run: wall time and CPU time (user + system of the command and its pool's workers,
the figure the load inflates least); then the medians, their ratios, and whether the two revisions
wrote the same files (byte for byte; for ``results.json`` also the largest relative change of any
number). ``--against DIR`` is another revision's checkout or export (its ``src/`` first on the path,
e.g. ``git archive <rev> src | tar -x -C DIR``). ``--options`` adds options to both commands (e.g.
``--options=--no-band`` or ``--options="--workers 1"``: with ``=``, as the value starts with a dash).

Run: ``python benchmarks/bench_reproduce_cli.py [--against DIR] [--repeat 3] [--options='...']``.
The load average is printed before and after each run: timings under load are not final, their
ratio is the figure.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_job(src: Path, work: Path, out: str, options: list[str]) -> tuple[float, float]:
    """(wall s, CPU s) of ``rotor-id reproduce --out OUT`` in ``work`` with ``src`` first on the path."""
    cmd = [sys.executable, "-m", "rotor_id.cli", "reproduce", "--out", out, *options]
    env = {**os.environ, "PYTHONPATH": str(src)}
    cpu0, t0 = _children_cpu_s(), time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=work)
    return time.perf_counter() - t0, _children_cpu_s() - cpu0


def _changes(a, b, path: str, out: list) -> None:
    """(relative change, path) of every float of two JSON trees, and (None, path) where anything else differs."""
    if isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys():
        for k in a:
            _changes(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _changes(x, y, f"{path}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float):
        if a != b:
            out.append((abs(a - b) / max(abs(a), abs(b)), path))
    elif a != b:  # a string, a flag or a count (e.g. a fit's evaluations)
        out.append((None, path))


def compare(a: Path, b: Path) -> None:
    """Print which files of two output folders differ and, for results.json, how."""
    names = sorted({str(p.relative_to(a)) for p in a.rglob("*") if p.is_file()}
                   | {str(p.relative_to(b)) for p in b.rglob("*") if p.is_file()})
    differing = [n for n in names if not (a / n).is_file() or not (b / n).is_file()
                 or (a / n).read_bytes() != (b / n).read_bytes()]
    print(f"  files: {len(names)}, differing: {len(differing)}" + (f" ({', '.join(differing)})" if differing else ""))
    if "results.json" in differing and (a / "results.json").is_file() and (b / "results.json").is_file():
        rows: list = []
        _changes(json.loads((a / "results.json").read_text()), json.loads((b / "results.json").read_text()), "", rows)
        numbers = sorted((r for r in rows if r[0] is not None), key=lambda r: -r[0])
        others = [p for d, p in rows if d is None]
        print(f"  results.json: {len(numbers)} floats changed" + (
            f", the largest by {numbers[0][0]:.3g} relative ({numbers[0][1]})" if numbers else ""))
        if others:
            print(f"  results.json: {len(others)} other values changed (strings, flags, counts), e.g. "
                  + ", ".join(others[:3]))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, help="another revision's tree (its src/ first on the path)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--options", type=str.split, default=[], metavar="'OPTIONS'",
                    help="options added to both commands, e.g. '--no-band'")
    args = ap.parse_args(argv)
    trees = {"this": ROOT / "src"}
    if args.against is not None:
        trees["against"] = args.against.resolve() / "src"
    wall: dict = {k: [] for k in trees}
    cpu: dict = {k: [] for k in trees}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "measurements").symlink_to(ROOT / "measurements")
        for _ in range(args.repeat):
            for name, src in trees.items():
                before = load()
                w, c = run_job(src, work, f"out_{name}", args.options)
                wall[name].append(w)
                cpu[name].append(c)
                print(f"[{before} -> {load()}] {name}: reproduce {' '.join(args.options)} wall {w:.2f} s, CPU {c:.2f} s",
                      flush=True)
        for label, runs in (("wall", wall), ("CPU", cpu)):
            med = {k: statistics.median(v) for k, v in runs.items()}
            line = f"median {label}: " + ", ".join(f"{k} {v:.2f} s" for k, v in med.items())
            if "against" in med:
                line += f"; ratio this / against {med['this'] / med['against']:.3f}"
            print(line)
        if "against" in trees:
            compare(work / "out_against", work / "out_this")


if __name__ == "__main__":
    main()
