"""The nine reconstructed rotors as committed files, their summary tables, and checks against other facts.

``python -m rotor_id.paper.reconstruction_files --out measurements/rotors --overwrite`` writes the
files of :func:`~rotor_id.paper.reconstruction.reconstruct_all`; ``--summary`` prints the markdown
tables of ``measurements/README.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path

from ..errors import InputError, ModelError
from . import consistency
from .reconstruction import (
    _LAYOUTS,
    Assumptions,
    l_ch_over_phi_ch_for_core_diameter,
    layout_variants,
    reconstruct_all,
    reconstruct_details,
)
from .tables import paper_rotor_names, rotor_file_stem, table1, table2

__all__ = ["frame_size_ratio_2pole", "l_ch_over_phi_ch_315iip_alternatives", "summary_markdown",
           "contradictions_markdown", "write_all", "main"]


def frame_size_ratio_2pole(assumptions: Assumptions | None = None) -> float:
    """Mean over distinct frame sizes of the reconstructed phi_CH / frame size, for the 2-pole rotors with L_CH/phi_CH.

    The three 355IIP rotors share a frame and are averaged first, so each
    frame size (225, 355, 400, 560) counts once. About 0.95.
    """
    by_frame: dict[int, list[float]] = {}
    for name, desc in table1().items():
        if desc.poles != 2 or table2()[name].l_ch_over_phi_ch == 0.0:
            continue
        rec = reconstruct_details(name, assumptions)
        by_frame.setdefault(desc.frame_size_mm, []).append(rec.phi_ch_m / (desc.frame_size_mm * 1e-3))
    return statistics.fmean(statistics.fmean(v) for v in by_frame.values())


def l_ch_over_phi_ch_315iip_alternatives(assumptions: Assumptions | None = None) -> dict[str, float]:
    """The candidate values of 315IIP's missing L_CH/phi_CH (Table 2 prints 0.00), none using measured frequencies.

    - ``plate_height_column`` (nominal, rounded to 1.69 in :class:`Assumptions`):
      the printed 'L_CH/phi_CO' column, which is L_CH/((phi_CH - phi_E)/2) for
      the eight other rotors, gives 6.17 x 1.21/4.42 = 1.689;
    - ``frame_size``: phi_CH = :func:`frame_size_ratio_2pole` x 315 mm (about
      0.30 m), then L_CH/phi_CH from the mass (about 2.2);
    - ``median_of_others``: median printed value of the other eight, 1.29
      (phi_CH would be 0.36 m, larger than on the 355-frame rotors);
    - ``column_as_labelled`` (rejected): reading the column as L_CH/phi_CO,
      6.17 x 1.68/2.21 = 4.69, a core four diameters long.
    """
    r = table2()["315IIP"]
    phi_ch = frame_size_ratio_2pole(assumptions) * 0.315
    return {
        "plate_height_column": consistency.l_ch_over_phi_ch_from_plate_height_column(r),
        "frame_size": l_ch_over_phi_ch_for_core_diameter("315IIP", phi_ch, assumptions),
        "median_of_others": consistency.median_l_ch_over_phi_ch(),
        "column_as_labelled": r.l_ch_over_phi_co * r.phi_co_over_phi_e / r.phi_ch_over_phi_e,
    }


# ------------------------------------------------------------------ reports
def summary_markdown(assumptions: Assumptions | None = None) -> str:
    """Markdown tables: the nine reconstructed rotors, and the outer shaft diameters under each layout variant."""
    recs = [reconstruct_details(name, assumptions) for name in paper_rotor_names()]
    lines = [
        "| rotor | phi_E mm | d_out mm | L_SHAFT m | L_CH m | phi_CH mm | phi_CO mm | M_SHAFT kg | M_CH kg | M_AC kg | core density kg/m3 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for x in recs:
        d_out = " / ".join(f"{d * 1e3:.1f}" for d in x.outer_diameters_m)
        lines.append(
            f"| {x.name} | {x.phi_e_m * 1e3:.1f} | {d_out} | {x.l_shaft_m:.3f} | {x.l_ch_m:.3f} | {x.phi_ch_m * 1e3:.1f} | "
            f"{x.phi_co_m * 1e3:.1f} | {x.m_shaft_kg:.1f} | {x.m_ch_kg:.1f} | {x.m_ac_kg:.2f} | {x.core_effective_density_kg_m3:.0f} |"
        )
    variants = layout_variants(assumptions)
    lines += [
        "",
        "| rotor | two_step d_out mm | stepped journal / end mm | uniform d mm | asymmetric: left / right outer length m |",
        "|---|---|---|---|---|",
    ]
    for name in paper_rotor_names():
        two = reconstruct_details(name, variants["two_step"])
        st = reconstruct_details(name, variants["stepped"])
        un = reconstruct_details(name, variants["uniform"])
        asym = reconstruct_details(name, variants["asymmetric"]).rotor
        lines.append(
            f"| {name} | {two.outer_diameters_m[0] * 1e3:.1f} | {st.outer_diameters_m[0] * 1e3:.1f} / {st.outer_diameters_m[1] * 1e3:.1f} | "
            f"{un.outer_diameters_m[0] * 1e3:.1f} | {asym.core.start_m:.3f} / {asym.shaft_length_m - asym.core.end_m:.3f} |"
        )
    return "\n".join(lines) + "\n"


def contradictions_markdown() -> str:
    """Markdown tables of Table 2's stated vs implied values (see :mod:`rotor_id.paper.consistency`)."""
    t2 = table2()
    lph = {c.name: c for c in consistency.l_ch_over_phi_co_check()}
    uni = {c.name: c for c in consistency.uniform_shaft_check()}
    hco = {c.name: c for c in consistency.h_co_check()}
    lines = [
        "| rotor | H_CO/R_E stated | phi_CO/phi_E - 1 | 'L_CH/phi_CO' stated | implied as labelled | implied L_CH/H_CH | M_T/M_SHAFT stated | uniform-phi_E solid-steel bound | needed density / steel |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def num(x: float | None, fmt: str = ".2f") -> str:
        return "n/a" if x is None else format(x, fmt)

    for name in paper_rotor_names():
        r, h, u = t2[name], hco[name], uni[name]
        c = lph.get(name)
        lines.append(
            f"| {name} | {h.stated:.2f} | {h.implied:.2f} | {r.l_ch_over_phi_co:.2f} | "
            f"{num(c.implied_as_labelled if c else None)} | {num(c.implied_as_plate_height if c else None)} | "
            f"{u.stated:.2f} | {u.solid_steel_bound:.2f} | {u.density_over_steel:.2f} |"
        )
    lines += ["", "| meaning tried for the 'L_CH/phi_CO' column | printed / candidate, min to max over 8 rotors |", "|---|---|"]
    for label, (lo, hi) in consistency.l_ch_over_phi_co_candidates().items():
        lines.append(f"| {label} | {lo:.3f} to {hi:.3f} |")
    alts = l_ch_over_phi_ch_315iip_alternatives()
    lines += ["", "| 315IIP L_CH/phi_CH option | value | phi_CH mm | L_SHAFT m |", "|---|---|---|---|"]
    for label, value in alts.items():
        rec = reconstruct_details("315IIP", Assumptions(l_ch_over_phi_ch_315iip=value))
        lines.append(f"| {label} | {value:.3f} | {rec.phi_ch_m * 1e3:.1f} | {rec.l_shaft_m:.3f} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ CLI
def write_all(out: str | Path, assumptions: Assumptions | None = None, *, overwrite: bool = False) -> list[Path]:
    """Write the nine reconstructed rotors to ``out/<stem>.toml`` (``355IIP(A)`` -> ``355IIP_A.toml``)."""
    from ..io.rotor_toml import write_rotor_toml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return [write_rotor_toml(rotor, out / f"{rotor_file_stem(rotor.name)}.toml", overwrite=overwrite) for rotor in reconstruct_all(assumptions)]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m rotor_id.paper.reconstruction_files [--out DIR] [--layout L] [--overwrite] [--summary]``."""
    parser = argparse.ArgumentParser(prog="python -m rotor_id.paper.reconstruction_files", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, help="folder for the nine TOML files (e.g. measurements/rotors)")
    parser.add_argument("--layout", choices=_LAYOUTS, default="two_step", help="shaft layout variant (default two_step)")
    parser.add_argument("--drive-end-fraction", type=float, default=0.5, help="left share of the outer shaft length (0.5 = centred)")
    parser.add_argument("--overwrite", action="store_true", help="replace existing files")
    parser.add_argument("--summary", action="store_true", help="print the markdown tables of measurements/README.md")
    args = parser.parse_args(argv)
    try:
        a = Assumptions(shaft_layout=args.layout, drive_end_fraction=args.drive_end_fraction)
        if args.out is not None:
            for path in write_all(args.out, a, overwrite=args.overwrite):
                print(path)
        if args.summary:
            print(summary_markdown(a))
            print(contradictions_markdown())
        if args.out is None and not args.summary:
            parser.error("nothing to do: give --out DIR and/or --summary")
    except (InputError, ModelError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
