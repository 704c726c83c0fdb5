"""The source paper's data: its tables (:mod:`.tables`), their consistency (:mod:`.consistency`)
and the nine rotor geometries reconstructed from them (:mod:`.reconstruction`).

The paper gives no drawings; the geometries in ``measurements/rotors/`` are
reconstructions from Table 1 (mass) and Table 2 (ratios) under the stated
:class:`~rotor_id.paper.reconstruction.Assumptions`, and anything fitted on
them inherits that uncertainty. Names are imported lazily, so
``python -m rotor_id.paper.reconstruction`` runs cleanly.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Assumptions": "reconstruction",
    "Reconstruction": "reconstruction",
    "layout_variants": "reconstruction",
    "reconstruct": "reconstruction",
    "reconstruct_all": "reconstruction",
    "reconstruct_details": "reconstruction",
    "paper_rotor_names": "tables",
    "rotor_file_stem": "tables",
    "table1": "tables",
    "table2": "tables",
    "table4": "tables",
    "table5": "tables",
    "table6": "tables",
    "table_frame": "tables",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
