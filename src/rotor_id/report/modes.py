"""Text and JSON of ``rotor-id modes`` (a :class:`~rotor_id.modal.table.ModesTable`); formatting only."""

from __future__ import annotations

from typing import Any

from ..modal.table import ModesTable, ParameterValue

__all__ = ["format_modes_text", "modes_to_dict"]


def modes_to_dict(table: ModesTable) -> dict[str, Any]:
    """The JSON object of ``rotor-id modes`` (without the CLI's provenance keys)."""
    p = table.parameter
    out: dict[str, Any] = {
        "rotor": table.rotor_name,
        "model": table.model,
        "method": table.method,
        "parameter": None if p is None else {"name": p.name, "value": p.value, "unit": p.unit},
        "n_dof": table.n_dof,
        "total_mass_kg": float(table.total_mass_kg),
        "frequencies_hz": [float(f) for f in table.frequencies_hz],
    }
    if table.positions_m is not None:
        out["positions_m"] = [float(x) for x in table.positions_m]
        out["shapes"] = [[float(v) for v in row] for row in table.shapes]
    return out


def _parameter_text(p: ParameterValue | None) -> str:
    if p is None:
        return "no free parameter"
    unit = "" if p.unit == "1" else f" {p.unit}"
    return f"{p.name} = {p.value:.6g}{unit}"


def format_modes_text(table: ModesTable, rotor_file: str) -> str:
    """The human-readable table of ``rotor-id modes``."""
    dofs = f"{table.n_dof} DOFs, " if table.n_dof else ""
    lines = [
        f"rotor {table.rotor_name} ({rotor_file})",
        f"model {table.model}: {_parameter_text(table.parameter)}",
        f"{dofs}model mass {table.total_mass_kg:.6g} kg; method {table.method}",
        "",
    ]
    header = f"{'mode':>4}  {'frequency_Hz':>12}"
    if table.positions_m is not None:
        header += "".join(f"  {f'w(x={x:.4g} m)':>14}" for x in table.positions_m)
    lines.append(header)
    for i, f in enumerate(table.frequencies_hz):
        row = f"{i + 1:>4}  {f:>12.2f}"
        if table.shapes is not None:
            row += "".join(f"  {v:>14.4f}" for v in table.shapes[i])
        lines.append(row)
    if table.positions_m is not None:
        lines.append("")
        lines.append("deflections: each mode normalised to max |w| = 1 over the positions given")
    return "\n".join(lines)
