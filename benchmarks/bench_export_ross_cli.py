"""Time of ``rotor-id export-ross`` with its default options, and of ROSS's free-free frequencies of its output,
this tree against another source tree, alternately in one run.

The case: 400IIP, branched, ``--param 2e10``, written as ``.toml`` and as ``.json``. For each tree (this
one's ``src`` and, with ``--baseline-src DIR``, e.g. an export of the branch point's ``src``), alternately
``--rounds`` times: the command in a fresh interpreter (ROSS's import included: what a user waits for),
its wall time and CPU time (user + system of the child); then, in one interpreter, the median of 3 calls of
``rotor_id.export.ross.lateral_frequencies_hz(load_ross(file), 4)`` on the JSON file, and the frequencies
(which must agree between the trees). Needs the ``ross`` extra. The environment is left as the user has
it. Printed: each tree's medians, their ratios, the load average.

    python benchmarks/bench_export_ross_cli.py [--baseline-src DIR] [--rounds 2]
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

HERE = Path(__file__).resolve().parent
ROTOR = HERE.parent / "measurements" / "rotors" / "400IIP.toml"
_FREQUENCIES = """
import json, statistics, sys, time
from rotor_id.export.ross import lateral_frequencies_hz, load_ross
rotor = load_ross(sys.argv[1])
times, hz = [], None
for _ in range(3):
    t0 = time.perf_counter(); hz = lateral_frequencies_hz(rotor, 4); times.append(time.perf_counter() - t0)
print(json.dumps({"seconds": statistics.median(times), "hz": hz.tolist()}))
"""


def _child(argv: list[str], src: Path) -> tuple[float, float, str]:
    """Wall and CPU seconds of ``argv`` run with ``src`` first on the path, and what it printed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, check=True, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(src)})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), done.stdout


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--baseline-src", type=Path, help="another tree's src folder to time against")
    p.add_argument("--rounds", type=int, default=2)
    args = p.parse_args()
    trees = {"this tree": HERE.parent / "src"}
    if args.baseline_src is not None:
        trees["baseline"] = args.baseline_src.resolve()
    rows: dict[tuple[str, str], list[float]] = {}
    hz: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as d:
        for _ in range(args.rounds):
            for name, src in trees.items():
                for suffix in ("toml", "json"):
                    out = Path(d) / f"{name.replace(' ', '_')}.{suffix}"
                    out.unlink(missing_ok=True)
                    cli = [sys.executable, "-m", "rotor_id.cli", "export-ross", str(ROTOR), "--model", "branched",
                           "--param", "2e10", "--out", str(out)]
                    wall, cpu, _ = _child(cli, src)
                    rows.setdefault((name, f"export-ross .{suffix} wall"), []).append(wall)
                    rows.setdefault((name, f"export-ross .{suffix} CPU"), []).append(cpu)
                _, _, text = _child([sys.executable, "-c", _FREQUENCIES, str(out)], src)
                result = json.loads(text)
                rows.setdefault((name, "lateral_frequencies_hz"), []).append(result["seconds"])
                hz[name] = result["hz"]
    med = {key: statistics.median(v) for key, v in rows.items()}
    for (name, what), seconds in med.items():
        print(f"{name:>9}: {what:28s} {seconds:6.2f} s")
    if "baseline" in trees:
        for what in dict.fromkeys(w for _, w in med):
            print(f"this tree / baseline, {what:28s} {med[('this tree', what)] / med[('baseline', what)]:.2f}")
        diff = max(abs(a / b - 1.0) for a, b in zip(hz["this tree"], hz["baseline"]))
        print(f"ROSS free-free frequencies {[round(f, 3) for f in hz['this tree']]} Hz; largest relative difference "
              f"between the trees {diff:.1e}")
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
