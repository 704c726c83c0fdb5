"""A geometry tolerance table for a paper rotor: the reconstruction's free choices as an ``[uncertainty]`` table.

The paper has no drawings; its nine rotor files are reconstructions from Tables 1-2 plus free
choices (:class:`rotor_id.paper.reconstruction.Assumptions`). :data:`~rotor_id.fleet.geometry.PAPER_PRIORS`
gives each choice a prior standard deviation. A rotor file states its tolerances as an
``[uncertainty]`` table of independent value paths (``docs/formats.md`` section 4), which the error
budget's geometry part reads (:mod:`rotor_id.budget.geometry`). This module turns the choices
into such a table for the committed (``two_step``) reconstruction:

1. each choice ``k`` (those that act on the ``two_step`` layout: not the ``stepped`` journal's two)
   is moved by ``+/- sd_k`` and the rotor reconstructed (so Table 1's masses and Table 2's ratios
   still hold);
2. every numeric value path ``j`` of the rotor file moves by ``c_jk = (p_j(+sd_k) - p_j(-sd_k)) / 2``;
3. the table's entry is ``s_j = sqrt(sum_k c_jk^2)`` (paths whose ``s_j`` is below
   :data:`NEGLIGIBLE` of their value are left out);
4. a path that cannot move by ``+/- s_j`` alone, the rest of the file kept, is left out and listed
   as ``tied``: the seat's diameter is the core's bore, the segment lengths and the core's start and
   length fit together (the rotor refuses one of them moved alone, as the budget's geometry part
   would). Their effect is in :func:`choice_changes_hz` only.

What step 3 drops: one choice moves several paths together (a denser core, a thinner shaft at the
same total mass). The table, read as independent paths, gives each frequency the variance
``sum_j (df/dp_j)^2 s_j^2`` where the choices give ``sum_k (sum_j df/dp_j c_jk)^2``: the two differ
by the cross terms. :func:`choice_changes_hz` computes the second, to compare (the study prints both).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError, ModelError
from ..geometry import Rotor
from ..value_paths import PATH_KEYS, get_value, replace_value
from .geometry import AXIAL_CHANNEL_PRIOR, L_CH_315IIP_PRIOR, PAPER_PRIORS

__all__ = ["STEPPED_ONLY", "NEGLIGIBLE", "ToleranceTable", "free_choices", "paper_tolerance_table", "value_paths",
           "with_tolerances", "uncertainty_toml", "choice_changes_hz"]

#: Free choices that act only on the 'stepped' shaft layout (not on the committed two_step files).
STEPPED_ONLY = ("stepped_journal_fraction", "journal_diameter_share")
#: A path whose table entry is below this fraction of its value is left out (rounding, not a tolerance).
NEGLIGIBLE = 1e-9


@dataclass(frozen=True)
class ToleranceTable:
    """The ``[uncertainty]`` table of one paper rotor from its reconstruction's free choices.

    ``rotor``: the paper name; ``choices``: ``(Assumptions field, sd)`` used; ``paths``: the value
    paths kept; ``std``: each path's standard uncertainty (its unit, SI), shape (n_paths,);
    ``by_choice``: ``c_jk`` (n_paths, n_choices), each choice's 1-sd move of each path;
    ``tied``: paths the choices move that cannot move alone (module docstring, step 4), left out;
    ``tied_std`` the entries they would have had.
    """

    rotor: str
    choices: tuple[tuple[str, float], ...]
    paths: tuple[str, ...]
    std: tuple[float, ...]
    by_choice: tuple[tuple[float, ...], ...]
    tied: tuple[str, ...] = ()
    tied_std: tuple[float, ...] = ()

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.paths, self.std))


def free_choices(name: str) -> tuple[tuple[str, float], ...]:
    """``(Assumptions field, prior sd)`` of the choices acting on rotor ``name``'s two_step reconstruction."""
    from ..paper.tables import table1, table2

    rows = [(f, sd) for f, sd, _ in PAPER_PRIORS if f not in STEPPED_ONLY]
    if table1()[name].has_axial_channels:
        rows.append(AXIAL_CHANNEL_PRIOR[:2])
    if table2()[name].l_ch_over_phi_ch == 0.0:
        rows.append(L_CH_315IIP_PRIOR[:2])
    return tuple(rows)


def value_paths(rotor: Rotor) -> tuple[str, ...]:
    """Every numeric value path the rotor sets (:mod:`rotor_id.value_paths`), in file order."""
    paths = [f"shaft.material.{k}" for k in PATH_KEYS["material"]]
    paths += [f"shaft.segments.{i + 1}.{k}" for i in range(len(rotor.segments)) for k in PATH_KEYS["segments"]]
    if rotor.core is not None:
        paths += [f"core.{k}" for k in PATH_KEYS["core"]]
    paths += [f"rings.{r.side}.{k}" for r in rotor.rings for k in PATH_KEYS["rings"]]
    paths += [f"discs.{i + 1}.{k}" for i in range(len(rotor.discs)) for k in PATH_KEYS["discs"]]
    out = []
    for p in paths:
        try:
            get_value(rotor, p)
        except InputError:  # an optional value the rotor does not set
            continue
        out.append(p)
    return tuple(out)


def paper_tolerance_table(name: str) -> ToleranceTable:
    """The table of paper rotor ``name`` (module docstring), on its two_step reconstruction."""
    from ..paper.reconstruction import layout_variants, reconstruct

    base = layout_variants()["two_step"]
    nominal = reconstruct(name, base)
    paths = value_paths(nominal)
    centre = np.array([get_value(nominal, p) for p in paths], float)
    choices = free_choices(name)
    cols = []
    for field, sd in choices:
        mean = float(getattr(base, field))
        moved = []
        for sign in (1.0, -1.0):
            rotor = reconstruct(name, dataclasses.replace(base, **{field: mean + sign * sd}))
            if value_paths(rotor) != paths:
                raise ModelError(f"{name}: {field} {sign * sd:+g} changes which values the rotor file sets; "
                                 "no path-by-path table holds it")
            moved.append(np.array([get_value(rotor, p) for p in paths], float))
        cols.append((moved[0] - moved[1]) / 2.0)
    c = np.array(cols, float).T.reshape(len(paths), len(choices))
    std = np.sqrt((c ** 2).sum(axis=1))
    moves = std > NEGLIGIBLE * np.maximum(np.abs(centre), 1e-300)
    alone = np.array([bool(m) and _movable(nominal, p, c0, sj) for p, m, c0, sj in zip(paths, moves, centre, std)])
    tied = moves & ~alone
    return ToleranceTable(name, choices, tuple(p for p, k in zip(paths, alone) if k),
                          tuple(float(s) for s in std[alone]), tuple(tuple(float(v) for v in row) for row in c[alone]),
                          tuple(p for p, t in zip(paths, tied) if t), tuple(float(s) for s in std[tied]))


def _movable(rotor: Rotor, path: str, centre: float, step: float) -> bool:
    """Whether the rotor accepts ``path`` moved alone by ``+/- step``."""
    try:
        for sign in (1.0, -1.0):
            replace_value(rotor, path, centre + sign * step)
    except InputError:
        return False
    return True


def with_tolerances(rotor: Rotor, table: ToleranceTable) -> Rotor:
    """``rotor`` (the bundled file of the same rotor) carrying ``table`` as its ``[uncertainty]`` table.

    Refused when the rotor already states one (the overlay would hide it) or names a path the table's
    reconstruction does not have."""
    if rotor.uncertainty:
        raise InputError("the rotor file already has an [uncertainty] table; the overlay would replace it",
                         file=rotor.source, field="uncertainty")
    for p in table.paths:
        get_value(rotor, p)  # an InputError names the path the file lacks
    return dataclasses.replace(rotor, uncertainty=tuple(table.as_dict().items()))


def uncertainty_toml(table: ToleranceTable) -> str:
    """The table as a rotor file's ``[uncertainty]`` section (formats.md section 4), with its source in comments."""
    lines = [f"# {table.rotor}: standard uncertainties from the reconstruction's free choices (1 sd each):",
             "#   " + ", ".join(f"{f} {sd:g}" for f, sd in table.choices),
             "# each path's entry: the root-sum-square of its moves over the choices (rotor_id.fleet.paper_tolerances)",
             *(["# left out, tied to other values (cannot move alone): " + ", ".join(table.tied)] if table.tied else []),
             "[uncertainty]"]
    lines += [f'"{p}" = {s:.6g}' for p, s in zip(table.paths, table.std)]
    return "\n".join(lines) + "\n"


def choice_changes_hz(model, values: Sequence[float], model_modes: Sequence[int], name: str) -> tuple[tuple[str, ...], np.ndarray]:
    """Each free choice's 1-sd frequency change, Hz, (n_choices, n_modes): the rotor reconstructed at
    ``+/- sd`` and the model rebuilt on it, solved at ``values`` (the correlated propagation the table drops)."""
    from ..budget.solves import paired_hz, variant
    from ..paper.reconstruction import layout_variants, reconstruct

    base = layout_variants()["two_step"]
    rows, names = [], []
    for field, sd in free_choices(name):
        mean = float(getattr(base, field))
        f = [paired_hz(variant(model, rotor=reconstruct(name, dataclasses.replace(base, **{field: mean + s * sd}))),
                       values, model_modes) for s in (1.0, -1.0)]
        rows.append(np.abs(f[0] - f[1]) / 2.0)
        names.append(field)
    return tuple(names), np.array(rows, float)
