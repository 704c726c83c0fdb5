"""The source paper's tables, read from the CSV transcriptions in ``measurements/``.

The paper ("Experimental evaluation of numerical models to represent the
stiffness of laminated rotor cores in electrical machines") tabulates nine
WEG squirrel-cage rotors. Its tables are transcribed cell by cell in
``measurements/paper/`` (Tables 1, 2, 4, 5, 6) and ``measurements/modes_table3.csv``
(Table 3, in the measured-modes format); ``tests/test_paper_tables.py``
checks every cell against the paper's text. This module loads them into
frozen dataclasses (SI units: kg, Pa, N/m; errors in per cent as printed) or
:class:`pandas.DataFrame` objects.

>>> paper_rotor_names()[:3]
('225IIP', '250IVP', '355IIP(A)')
>>> table1()["560IIP"].ventilation, table1()["560IIP"].bars
('axial_radial', 'copper')
>>> table2()["315IIP"].missing
('l_ch_over_phi_ch',)
>>> table5()["Average"].kc_n_per_m
51000000000.0
>>> rotor_file_stem("355IIP(A)")
'355IIP_A'
"""

from __future__ import annotations

import csv
import functools
import math
import os
import re
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from ..errors import InputError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "RotorDescription",
    "GeometricRatios",
    "ModelErrors",
    "ParametersAtMinimum",
    "measurements_dir",
    "paper_dir",
    "modes_table3_path",
    "rotors_dir",
    "paper_rotor_names",
    "rotor_file_stem",
    "table1",
    "table2",
    "table4",
    "table5",
    "table6",
    "table_frame",
]

#: Environment variable that overrides the location of ``measurements/``.
MEASUREMENTS_ENV = "ROTOR_ID_MEASUREMENTS"

_FILES = {
    1: "table1_rotors.csv",
    2: "table2_ratios.csv",
    4: "table4_min_error.csv",
    5: "table5_parameters.csv",
    6: "table6_fixed_error.csv",
}


# ------------------------------------------------------------------ locations
def measurements_dir() -> Path:
    """The repository's ``measurements/`` folder (or ``$ROTOR_ID_MEASUREMENTS``).

    Found relative to this file (``src/rotor_id/paper/tables.py`` -> repo root),
    which works for the source tree and an editable install.
    """
    env = os.environ.get(MEASUREMENTS_ENV)
    path = Path(env) if env else Path(__file__).resolve().parents[3] / "measurements"
    if not (path / "paper").is_dir():
        raise InputError(
            "the measurements folder with paper/ was not found; run from a source checkout "
            f"(editable install) or set ${MEASUREMENTS_ENV}",
            file=str(path),
        )
    return path


def paper_dir() -> Path:
    """``measurements/paper/``, the CSV transcriptions of Tables 1, 2, 4, 5, 6."""
    return measurements_dir() / "paper"


def modes_table3_path() -> Path:
    """``measurements/modes_table3.csv``: Table 3 in the measured-modes format (Hz)."""
    return measurements_dir() / "modes_table3.csv"


def rotors_dir() -> Path:
    """``measurements/rotors/``: the reconstructed geometries, one TOML per rotor."""
    return measurements_dir() / "rotors"


def rotor_file_stem(name: str) -> str:
    """File stem for a rotor name: parentheses become an underscore suffix (``355IIP(A)`` -> ``355IIP_A``)."""
    return re.sub(r"\((\w+)\)", r"_\1", name)


# ------------------------------------------------------------------ records
@dataclass(frozen=True)
class RotorDescription:
    """Table 1: one rotor's mass and construction."""

    name: str
    mass_kg: float
    """Total rotor mass, kg."""
    bars: Literal["aluminium", "copper"]
    """Metal of the cage bars (and, by assumption, the shorting rings)."""
    ventilation: Literal["none", "axial", "axial_radial"]
    characteristics: str
    """The paper's text for the rotor's group."""

    @property
    def has_axial_channels(self) -> bool:
        return self.ventilation in ("axial", "axial_radial")

    @property
    def has_radial_channels(self) -> bool:
        return self.ventilation == "axial_radial"

    @property
    def frame_size_mm(self) -> int:
        """The first three figures of the name: the rotor (frame) size, mm."""
        return int(self.name[:3])

    @property
    def poles(self) -> int:
        """Number of poles from the Roman numeral (IIP -> 2, IVP -> 4)."""
        numeral = re.match(r"\d{3}([IVX]+)P", self.name).group(1)
        return {"II": 2, "IV": 4, "VI": 6, "VIII": 8}[numeral]


@dataclass(frozen=True)
class GeometricRatios:
    """Table 2: the seven printed ratios (dimensionless), exactly as printed (0.00 = not given)."""

    name: str
    l_ch_over_l_shaft: float
    phi_ch_over_phi_e: float
    phi_co_over_phi_e: float
    h_co_over_r_e: float
    m_t_over_m_shaft: float
    l_ch_over_phi_ch: float
    l_ch_over_phi_co: float
    """Printed as L_CH/phi_CO; see :mod:`rotor_id.paper.consistency`: it is L_CH/((phi_CH - phi_E)/2)."""

    @property
    def missing(self) -> tuple[str, ...]:
        """Names of the ratios printed as 0.00 (not given)."""
        return tuple(f.name for f in fields(self) if f.name != "name" and getattr(self, f.name) == 0.0)


@dataclass(frozen=True)
class ModelErrors:
    """Table 4 (minimum error, with ``n_modes``) or Table 6 (fixed parameter, ``n_modes`` None), per cent."""

    name: str
    model01_pct: float
    model02_pct: float
    model03_pct: float
    n_modes: int | None = None


@dataclass(frozen=True)
class ParametersAtMinimum:
    """Table 5: each model's parameter at its minimum error (rotor ``"Average"`` is the paper's mean row)."""

    name: str
    pt: float
    """Model 01 diameter increase, a fraction (23.9 % -> 0.239)."""
    e_core_pa: float
    """Model 02 equivalent Young's modulus of the core, Pa."""
    kc_n_per_m: float
    """Model 03 total interface spring stiffness, N/m."""


# ------------------------------------------------------------------ reading
def _read_rows(number: int, columns: tuple[str, ...]) -> list[dict[str, str]]:
    path = paper_dir() / _FILES[number]
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = tuple(reader.fieldnames or ())
            if header != columns:
                raise InputError(f"header must be {','.join(columns)}, got {','.join(header)}", file=str(path), field="row 1")
            rows = list(reader)
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=str(path)) from None
    for i, row in enumerate(rows, start=2):
        if None in row or any(value is None for value in row.values()):
            raise InputError(
                f"expected {len(columns)} cells (quote a text cell that holds a comma)", file=str(path), field=f"row {i}"
            )
        row["_where"] = f"row {i}"
        row["_file"] = str(path)
    return rows


def _float(row: dict[str, str], key: str) -> float:
    text = (row.get(key) or "").strip()
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{key}: not a number: {text!r}", file=row["_file"], field=row["_where"]) from None
    if not math.isfinite(value):
        raise InputError(f"{key}: must be finite, got {text!r}", file=row["_file"], field=row["_where"])
    return value


def _choice(row: dict[str, str], key: str, allowed: tuple[str, ...]) -> str:
    value = row[key].strip()
    if value not in allowed:
        raise InputError(f"{key}: must be one of {', '.join(allowed)}, got {value!r}", file=row["_file"], field=row["_where"])
    return value


@functools.cache
def table1() -> dict[str, RotorDescription]:
    """Table 1 as ``{name: RotorDescription}``, in the paper's order."""
    out = {}
    for row in _read_rows(1, ("rotor", "mass_kg", "bars", "ventilation", "characteristics")):
        out[row["rotor"]] = RotorDescription(
            name=row["rotor"],
            mass_kg=_float(row, "mass_kg"),
            bars=_choice(row, "bars", ("aluminium", "copper")),
            ventilation=_choice(row, "ventilation", ("none", "axial", "axial_radial")),
            characteristics=row["characteristics"],
        )
    return out


def paper_rotor_names() -> tuple[str, ...]:
    """The nine rotor names in the paper's order (Table 1)."""
    return tuple(table1())


_T2_COLUMNS = (
    "rotor",
    "L_CH_over_L_SHAFT",
    "phi_CH_over_phi_E",
    "phi_CO_over_phi_E",
    "H_CO_over_R_E",
    "M_T_over_M_SHAFT",
    "L_CH_over_phi_CH",
    "L_CH_over_phi_CO",
)


@functools.cache
def table2() -> dict[str, GeometricRatios]:
    """Table 2 as ``{name: GeometricRatios}``, values as printed (0.00 kept as 0.0)."""
    out = {}
    for row in _read_rows(2, _T2_COLUMNS):
        values = [_float(row, key) for key in _T2_COLUMNS[1:]]
        out[row["rotor"]] = GeometricRatios(row["rotor"], *values)
    return out


def _errors(number: int, with_modes: bool) -> dict[str, ModelErrors]:
    columns = ("rotor", "model01_pct", "model02_pct", "model03_pct") + (("n_modes",) if with_modes else ())
    out = {}
    for row in _read_rows(number, columns):
        n_modes = int(_float(row, "n_modes")) if with_modes else None
        out[row["rotor"]] = ModelErrors(row["rotor"], *(_float(row, k) for k in columns[1:4]), n_modes=n_modes)
    return out


@functools.cache
def table4() -> dict[str, ModelErrors]:
    """Table 4: minimum average frequency error per model, per cent, and the number of modes used."""
    return _errors(4, with_modes=True)


@functools.cache
def table5() -> dict[str, ParametersAtMinimum]:
    """Table 5: parameters at the minimum error (pt fraction, E_core Pa, Kc N/m), plus ``"Average"``."""
    out = {}
    for row in _read_rows(5, ("rotor", "pt", "E_core_pa", "Kc_n_per_m")):
        out[row["rotor"]] = ParametersAtMinimum(row["rotor"], _float(row, "pt"), _float(row, "E_core_pa"), _float(row, "Kc_n_per_m"))
    return out


@functools.cache
def table6() -> dict[str, ModelErrors]:
    """Table 6: average error with each model's parameter fixed at the Table 5 average, per cent."""
    return _errors(6, with_modes=False)


def table_frame(number: int) -> pd.DataFrame:
    """Table ``number`` (1, 2, 3, 4, 5 or 6) as a DataFrame indexed by rotor, columns as in the CSV.

    Table 3 comes from ``modes_table3.csv`` as a rotor x mode table of Hz
    (NaN where the paper prints ``-``).
    """
    import pandas as pd  # noqa: PLC0415 - this function's only: about 0.5 s of every import of the paper's tables

    if number == 3:
        frame = pd.read_csv(modes_table3_path(), dtype={"rotor": str}, na_values=["-"], keep_default_na=False)
        frame["frequency_hz"] = pd.to_numeric(frame["frequency_hz"])
        wide = frame.pivot(index="rotor", columns="mode", values="frequency_hz")
        return wide.reindex(paper_rotor_names())
    if number not in _FILES:
        raise InputError(f"the paper has Tables 1 to 6, got {number!r}", field="number")
    frame = pd.read_csv(paper_dir() / _FILES[number], dtype={"rotor": str}, keep_default_na=False)
    return frame.set_index("rotor")
