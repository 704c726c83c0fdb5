"""The settings of a per-rotor fit that are not data: :class:`FitOptions`, validated in one place.

``fit_rotor(model, measured, params=..., solver="ipopt")`` builds one from its keywords and passes
it down; :func:`~rotor_id.fit.batch.fit_many` takes one for every case.

>>> FitOptions(solver="ipopt", per_mode=False).solver
'ipopt'
>>> FitOptions(solver="newton")
Traceback (most recent call last):
...
rotor_id.errors.InputError: solver: solver must be one of 'scipy', 'ipopt', got 'newton'
"""

from __future__ import annotations

from dataclasses import dataclass

from ..budget.repeatability import checked_repeatability_pct
from ..errors import InputError

__all__ = ["FitOptions", "SOLVERS", "NOISE_MODELS"]

#: The fit's solver paths (:mod:`rotor_id.fit.single`): the engine's own refinement, or IPOPT.
SOLVERS = ("scipy", "ipopt")
#: Where each measured frequency's sigma comes from (:mod:`rotor_id.fit.budgeted`).
NOISE_MODELS = ("budget", "measured")


def _one_of(name: str, value: object, valid: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in valid:
        raise InputError(f"{name} must be one of {', '.join(map(repr, valid))}, got {value!r}", field=name)


@dataclass(frozen=True)
class FitOptions:
    """How to fit, the same for every rotor it is applied to.

    Attributes
    ----------
    solver: ``"scipy"`` (default) or ``"ipopt"`` (:data:`SOLVERS`).
    per_mode: also find, for each mode alone, the parameter values reproducing it (one-parameter fits).
    max_iterations: a cap on each local refinement (a positive integer), ``None``: none.
    tolerance: the several-parameter refinement's xtol, ftol and gtol, in (0, 1); ``None``: the
        engine's :data:`~rotor_id.fit.engine.TRF_TOLERANCE`.
    noise_model: ``"budget"`` (default: each sigma the error budget's total) or ``"measured"``
        (the file's ``std_hz``) (:data:`NOISE_MODELS`).
    repeatability_pct: the budget's repeatability floor, % of each frequency (finite, >= 0;
        ``None``: :data:`rotor_id.budget.DEFAULT_REPEATABILITY_PCT`); with ``"budget"`` only.
    shape_repeatability_pct: the shapes' budget's repeatability floor, % of each mode's largest
        |amplitude| (finite, >= 0; ``None``: :data:`rotor_id.budget.DEFAULT_SHAPE_REPEATABILITY_PCT`);
        with ``"budget"`` only.

    Raises
    ------
    InputError: a bad value, naming the field (and the valid values where there is a list).
    """

    solver: str = "scipy"
    per_mode: bool = True
    max_iterations: int | None = None
    tolerance: float | None = None
    noise_model: str = "budget"
    repeatability_pct: float | None = None
    shape_repeatability_pct: float | None = None

    def __post_init__(self) -> None:
        _one_of("solver", self.solver, SOLVERS)
        _one_of("noise_model", self.noise_model, NOISE_MODELS)
        if not isinstance(self.per_mode, bool):
            raise InputError(f"per_mode must be True or False, got {self.per_mode!r}", field="per_mode")
        m = self.max_iterations
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise InputError(f"max_iterations must be a positive integer or None, got {m!r}", field="max_iterations")
        t = self.tolerance
        if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 < t < 1.0):
            raise InputError(f"tolerance must be a number in (0, 1) or None, got {t!r}", field="tolerance")
        for name in ("repeatability_pct", "shape_repeatability_pct"):
            if getattr(self, name) is not None:
                if self.noise_model != "budget":
                    raise InputError(f"{name} applies to noise_model='budget' only", field=name)
                checked_repeatability_pct(getattr(self, name), field=name)
