"""The paper's nine rotors diagnosed before and after a geometry tolerance table for the reconstruction's free choices.

The study is :mod:`rotor_id.fleet.tolerance_study` (three settings per rotor: the paper study's 1 %
default sigma; the error budget as ``rotor-id diagnose`` uses it; the budget with the tolerance
table of :mod:`rotor_id.fleet.paper_tolerances` overlaid on the bundled rotor file). The bundled
files are not changed; ``--write-dir DIR`` writes each bundled file with the table appended as
its ``[uncertainty]`` section (for ``rotor-id diagnose DIR/<rotor>.toml measurements/modes_table3.csv``).

Run (one command): ``PYTHONPATH=src nice -n 10 python benchmarks/paper_tolerance_study.py``
(``--rotors 225IIP 400IIP`` for a subset; ``--models`` for other base models; ``--workers N``: N rotors
at a time, each in its own process, :mod:`rotor_id.parallel`; the rows print as each group of N ends).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

from rotor_id.fleet.paper_tolerances import paper_tolerance_table, uncertainty_toml
from rotor_id.fleet.tolerance_study import SETTINGS, tolerance_row
from rotor_id.io.atomic import write_folder
from rotor_id.parallel import executor_scope, map_cases
from rotor_id.paper.tables import paper_rotor_names, rotor_file_stem, rotors_dir


def _cell(v) -> str:
    if v.cause == "unexplained":
        return f"unexplained (closest {v.closest})"
    return "consistent" if v.verdict == "consistent" else v.cause


def _pct(values) -> str:
    return "/".join(f"{x:.1f}" for x in values)


def _row(item: tuple[str, str]):
    """:func:`tolerance_row` of ``(rotor, base model)``, in a worker (warnings off there too)."""
    warnings.simplefilter("ignore")
    return tolerance_row(*item)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotors", nargs="+", help="a subset of the nine (default: all)")
    ap.add_argument("--models", nargs="+", default=["branched"], help="base models (default branched)")
    ap.add_argument("--write-dir", metavar="DIR", help="write the bundled rotor files with the table appended (a new folder)")
    ap.add_argument("--workers", type=int, default=1, help="rotors diagnosed at a time (default 1: this process)")
    ap.add_argument("--show-tables", action="store_true", help="print each rotor's [uncertainty] table")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    names = [n for n in paper_rotor_names() if args.rotors is None or n in args.rotors]
    if args.write_dir:
        files = {f"{rotor_file_stem(n)}.toml": ((rotors_dir() / f"{rotor_file_stem(n)}.toml").read_text().rstrip("\n")
                                                 + "\n\n" + uncertainty_toml(paper_tolerance_table(n))).encode()
                 for n in names}
        write_folder(files, args.write_dir, protect=[rotors_dir()])
        print(f"# {len(files)} rotor files with tolerance tables written to {args.write_dir}/")
    print("# Table 3 frequencies (no std_hz); every candidate that can exist on the rotor and spurious modes; "
          f"held-out errors off (no effect on the verdict); {args.workers} workers, load {os.getloadavg()[0]:.1f} at the start")
    print("# settings: paper = the paper study's default sigma 1 % f; budget = the error budget as sigma (CLI default), "
          "no [uncertainty]; budget+tolerances = the budget with the reconstruction's free choices as [uncertainty]; "
          "budget+choices = that budget, its geometry part the choices propagated with their correlations")
    t_all = time.perf_counter()
    for model in args.models:
        rows = []
        print(f"\n## base model {model}")
        print(f"{'rotor':10s} | " + " | ".join(f"{s:44s}" for s in SETTINGS)
              + " | sigma % f per setting (mode 1/2/..) | geometry % f: table / correlated")
        with executor_scope(workers=args.workers) as ex:
            for start in range(0, len(names), args.workers):
                group = names[start:start + args.workers]
                t0 = time.perf_counter()
                done = map_cases(_row, [(name, model) for name in group], executor=ex)
                for name, row in zip(group, done):
                    rows.append(row)
                    if args.show_tables:
                        print(uncertainty_toml(row.table))
                    v = row.verdicts
                    sig = " ; ".join(_pct(v[s].sigma_pct) for s in SETTINGS)
                    print(f"{name:10s} | " + " | ".join(f"{_cell(v[s]):44s}" for s in SETTINGS)
                          + f" | {sig} | {_pct(row.geometry_table_pct)} / {_pct(row.geometry_correlated_pct)}"
                          + f"   [{time.perf_counter() - t0:.0f} s for {len(group)}]", flush=True)
        for s in SETTINGS:
            n_un = sum(r.verdicts[s].cause == "unexplained" for r in rows)
            n_con = sum(r.verdicts[s].verdict == "consistent" for r in rows)
            print(f"# {model}, {s:18s}: {n_un} of {len(rows)} unexplained, {n_con} consistent, "
                  f"{len(rows) - n_un - n_con} with a named cause")
    print(f"# total {time.perf_counter() - t_all:.0f} s, load {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
