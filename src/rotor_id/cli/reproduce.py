"""``rotor-id reproduce``: the paper's study on the bundled data (parse and format only)."""

from __future__ import annotations

import argparse

from ._common import EXIT_OK, add_executor_arguments, executor_from, show_progress

HELP = "the paper's study on the bundled data: Tables 4-6, error curves, reconstruction band"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="reproduce_out", metavar="DIR",
                   help="output folder, replaced whole when the run succeeds (default: reproduce_out)")
    p.add_argument("--no-band", action="store_true",
                   help="skip the other shaft-layout reconstructions (no uncertainty band; faster)")
    add_executor_arguments(p, default_workers=2)
    p.add_argument("--discrepancy", action="store_true",
                   help="also diagnose every rotor (rotor_id.discrepancy; with the band: the branched model over the shaft "
                        "layouts and 4 band members of rotor_id.paper.band) and add it to the summary (minutes more)")
    p.add_argument("--fleet", action="store_true",
                   help="also calibrate the nine rotors hierarchically with geometry as an unknown (rotor_id.fleet) "
                        "with the baselines beside it and the ceiling over the reconstruction's prior, "
                        "and add it to the summary (about 10 minutes more on a loaded 2-core machine)")


def summary_headline(summary: str) -> str:
    """The summary's Table 4 and its findings: what a run should show on the terminal."""
    sections = summary.split("\n## ")
    keep = [sec for sec in sections if sec.startswith(("Table 4", "Where our numbers differ"))]
    return "\n\n".join("## " + sec.strip() for sec in keep)


def run(args: argparse.Namespace) -> int:
    from ..paper.reproduce import reproduce

    sections = []
    if args.fleet:  # the fleet layer sits above the paper's: its section is passed in from here
        from ..fleet.paper_study import reproduce_section

        sections.append(reproduce_section)
    with executor_from(args) as run:
        files = reproduce(args.out, band=not args.no_band, discrepancy=args.discrepancy, sections=sections,
                          progress=show_progress(args), **run)
    print(summary_headline(files["summary.md"].decode()))
    print(f"\n{len(files)} files written to {args.out}/ (summary.md, tables as CSV, figures/)")
    return EXIT_OK
