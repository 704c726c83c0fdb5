"""The geometry priors a fleet calibration takes, by source: a rotor file's or a paper reconstruction's.

The prior itself (:class:`~rotor_id.geometry_prior.GeometryPrior`, its nuisances and a file's
``[uncertainty]`` table) is in :mod:`rotor_id.geometry_prior`; the paper reconstructions' free
choices (:data:`~rotor_id.paper.priors.PAPER_PRIORS`, :func:`~rotor_id.paper.priors.paper_geometry`)
in :mod:`rotor_id.paper.priors`, where the paper's other facts are. Their names are importable
from here too, for the fleet's callers; :func:`geometry_for` picks one by the command line's name.

>>> geometry_for(paper_geometry("225IIP").rotor, "paper").source
'paper'
"""

from __future__ import annotations

from ..errors import InputError
from ..geometry import Rotor
from ..geometry_prior import GeometryPrior, NuisancePrior, no_geometry, uncertainty_geometry
from ..paper.priors import (AXIAL_CHANNEL_PRIOR, JOURNAL_SHARE, L_CH_315IIP_PRIOR, NOT_NUISANCES, PAPER_LAYOUT, PAPER_PRIORS,
                            paper_geometry)
from ..paper.tables import paper_rotor_names

__all__ = ["NuisancePrior", "GeometryPrior", "PAPER_PRIORS", "PAPER_LAYOUT", "NOT_NUISANCES", "JOURNAL_SHARE",
           "AXIAL_CHANNEL_PRIOR", "L_CH_315IIP_PRIOR", "paper_geometry", "uncertainty_geometry", "no_geometry", "geometry_for"]


def geometry_for(rotor: Rotor, source: str) -> GeometryPrior:
    """``"file"``: the rotor's ``[uncertainty]`` table; ``"paper"``: the paper reconstruction of the rotor's name."""
    if source == "file":
        return uncertainty_geometry(rotor)
    if source == "paper":
        if rotor.name not in paper_rotor_names():
            raise InputError(f"rotor {rotor.name!r} is not one of the paper's ({', '.join(paper_rotor_names())})", file=rotor.source, field="name")
        return paper_geometry(rotor.name)
    raise InputError(f"unknown geometry source {source!r}; valid: file, paper", field="geometry")
