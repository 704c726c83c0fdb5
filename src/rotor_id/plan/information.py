"""What a test at the candidate stations can see: exact sensitivities and mechanism effects there.

At the planning value ``p0`` of the core parameter (its fit variable ``u``:
log10 p for a log-scale parameter, as :mod:`rotor_id.fit` fits it), for the
``n_modes`` lowest elastic modes:

- ``df_du`` (n_modes,): the exact frequency sensitivities
  (:func:`~rotor_id.modal.frequency_sensitivities`), per unit of ``u``;
- ``shapes`` (n_candidates, n_modes): each mode's surface deflection at the
  candidates (:func:`~rotor_id.modal.shapes.residual.station_shapes`, the fit's
  own), scaled to a largest ``|.|`` of 1 over the candidates; ``dshapes_du``
  the same scale times Nelson's exact derivative (station matrix included);
- per mechanism of the library (:mod:`rotor_id.models.extensions`, those that
  apply to the rotor): the **secant** from its neutral values to its probe
  values (``Extension.probe_values``, a clearly present but plausible
  magnitude, as the diagnosis's screening uses), in the frequencies
  (``df_hz``) and in the scaled shapes (``dshapes``, the probe's shapes
  scaled by the base mode's scale and signed like it).

The noise (the weights), stated and never defaulted silently: the frequency
standard deviation ``sigma_hz`` per mode (an error budget's, when one is
given) or ``frequency_std_pct`` percent of each frequency; the shape
amplitudes' standard deviation ``shape_std`` in the scale above (a fraction of
the mode's largest amplitude over the candidates, the same at every station,
as :func:`rotor_id.synthetic.synthesize` adds it).

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09),
...               ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> d = plan_data(rotor, "branched", candidates_m=[0.0, 0.2, 0.4, 0.6, 0.8], mechanisms=("core_mass",))
>>> d.shapes.shape, [m.name for m in d.mechanisms], bool(abs(abs(d.shapes).max(axis=0) - 1.0).max() < 1e-12)
((5, 4), ['core_mass'], True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError, ModelError, RotorIdError
from ..modal.shapes import station_shapes
from ..geometry import Rotor
from ..modal import frequency_sensitivities, mode_shape_sensitivities, solve_modes, station_matrix
from ..models import build_model
from ..models.base import ModelOptions
from ..parameter import ParameterSpec
from ..models.extensions import EXTENSIONS, applicable_extensions
from .candidates import candidate_positions, check_candidates

__all__ = ["DEFAULT_FREQUENCY_STD_PCT", "DEFAULT_SHAPE_STD", "N_CURVE", "Mechanism", "PlanData", "plan_data"]

#: Frequency std, % of each frequency, when no error budget is given (the diagnosis benchmark's 0.3 %).
DEFAULT_FREQUENCY_STD_PCT = 0.3
#: Shape amplitude std, x each mode's largest amplitude over the candidates (the diagnosis benchmark's 0.02).
DEFAULT_SHAPE_STD = 0.02
#: Points of the shape curves along the shaft (figures only).
N_CURVE = 201


@dataclass(frozen=True, eq=False)
class Mechanism:
    """One library mechanism's secant at the candidates: ``probe`` (parameter name -> SI value), the frequency
    change ``df_hz`` (n_modes,) and the scaled shape change ``dshapes`` (n_candidates, n_modes)."""

    name: str
    probe: dict[str, float]
    df_hz: np.ndarray
    dshapes: np.ndarray


@dataclass(frozen=True, eq=False)
class PlanData:
    """Everything the station choice needs (module docstring); arrays over modes and candidates.

    ``parameter``: the core parameter's spec, ``value`` its planning value (SI);
    ``frequencies_hz``, ``sigma_hz``, ``df_du`` (n_modes,); ``shapes``, ``dshapes_du``
    (n_candidates, n_modes); ``shape_std`` (dimensionless, the scale of ``shapes``);
    ``mechanisms``; ``curve_m`` (:data:`N_CURVE`,) and ``curve_shapes`` (N_CURVE, n_modes): the scaled
    surface deflection along the whole shaft (for figures); ``notes``: mechanisms left out and why.
    """

    rotor: str
    model: str
    parameter: ParameterSpec
    value: float
    candidates_m: np.ndarray
    frequencies_hz: np.ndarray
    sigma_hz: np.ndarray
    sigma_basis: str
    df_du: np.ndarray
    shapes: np.ndarray
    dshapes_du: np.ndarray
    shape_std: float
    mechanisms: tuple[Mechanism, ...]
    curve_m: np.ndarray
    curve_shapes: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    def dp_du(self) -> float:
        """d p / d u at the planning value: p ln 10 for a log-scale parameter, else 1."""
        return self.value * math.log(10.0) if self.parameter.log_scale else 1.0

    def restricted(self, modes: Sequence[int]) -> "PlanData":
        """The same data on the 0-based ``modes`` only (those in the test's band)."""
        k = np.asarray(list(modes), dtype=int)
        mechs = tuple(replace(m, df_hz=m.df_hz[k], dshapes=m.dshapes[:, k]) for m in self.mechanisms)
        return replace(self, frequencies_hz=self.frequencies_hz[k], sigma_hz=self.sigma_hz[k], df_du=self.df_du[k],
                       shapes=self.shapes[:, k], dshapes_du=self.dshapes_du[:, k], mechanisms=mechs,
                       curve_shapes=self.curve_shapes[:, k])


def _sigma(frequencies_hz: np.ndarray, sigma_hz, frequency_std_pct: float) -> tuple[np.ndarray, str]:
    if sigma_hz is None:
        if not (math.isfinite(frequency_std_pct) and frequency_std_pct > 0):
            raise InputError(f"frequency_std_pct must be positive and finite, got {frequency_std_pct!r}", field="frequency_std_pct")
        return frequency_std_pct / 100.0 * frequencies_hz, f"{frequency_std_pct:g} % of each frequency"
    s = np.atleast_1d(np.asarray(sigma_hz, dtype=float))
    if s.shape != frequencies_hz.shape or not np.all(np.isfinite(s) & (s > 0)):
        raise InputError(f"sigma_hz must give {frequencies_hz.size} positive finite values (one per mode), got {s.tolist()}",
                         field="sigma_hz")
    return s, "given per mode (sigma_hz)"


def _scaled_shapes(modes, x: np.ndarray, dphi: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(shapes, derivatives, scales): each mode's deflection at ``x`` over its largest |.| there."""
    cols = [station_shapes(modes, x, k, dphi) for k in range(n)]
    shapes = np.column_stack([c[0] for c in cols])
    deriv = np.column_stack([c[1][:, 0] for c in cols])
    scale = 1.0 / np.max(np.abs(shapes), axis=0)
    return shapes * scale, deriv * scale, scale


def _mechanism(rotor: Rotor, model_name: str, options: ModelOptions, name: str, value: float, x: np.ndarray,
               base_hz: np.ndarray, base_shapes: np.ndarray, scale: np.ndarray) -> Mechanism:
    ext_model = build_model(rotor, model_name, replace(options, extensions=(name,)))
    probe = dict(zip([p.name for p in EXTENSIONS[name].parameters(rotor)], EXTENSIONS[name].probe_values(rotor)))
    values = np.array([value, *probe.values()])
    n = base_hz.size
    modes = solve_modes(ext_model, values, n)
    shapes = (station_matrix(ext_model, x, values) @ modes.shapes[:, :n]) * scale
    shapes *= np.where(np.einsum("ij,ij->j", shapes, base_shapes) < 0, -1.0, 1.0)
    return Mechanism(name, {k: float(v) for k, v in probe.items()}, modes.frequencies_hz[:n] - base_hz, shapes - base_shapes)


def plan_data(
    rotor: Rotor,
    model_name: str,
    *,
    value: float | None = None,
    n_modes: int = 4,
    candidates_m: Sequence[float] | None = None,
    frequency_std_pct: float = DEFAULT_FREQUENCY_STD_PCT,
    sigma_hz: Sequence[float] | None = None,
    shape_std: float = DEFAULT_SHAPE_STD,
    mechanisms: Sequence[str] | None = None,
    options: ModelOptions | None = None,
) -> PlanData:
    """The :class:`PlanData` of ``rotor`` under core model ``model_name`` at ``value`` (SI; default the model's).

    ``candidates_m``: the user's positions (checked by :func:`~rotor_id.plan.candidates.check_candidates`),
    default :func:`~rotor_id.plan.candidates.candidate_positions`; ``sigma_hz`` (n_modes,) wins over
    ``frequency_std_pct``; ``mechanisms``: library names (default every one that applies to the rotor).
    A model without exactly one parameter is a :class:`ModelError` (nothing to plan the test for).
    """
    opts = options or ModelOptions()
    model = build_model(rotor, model_name, opts)
    if model.n_parameters != 1:
        raise ModelError(f"the {model_name!r} model has {model.n_parameters} parameters: a test is planned for one "
                         "core parameter (equivalent, unbranched or branched)")
    if not (math.isfinite(shape_std) and shape_std > 0):
        raise InputError(f"shape_std must be positive and finite, got {shape_std!r}", field="shape_std")
    if n_modes < 1:
        raise InputError(f"n_modes must be at least 1, got {n_modes}", field="n_modes")
    spec = model.parameters[0]
    p0 = model.check_values(None if value is None else [value])
    x = candidate_positions(rotor) if candidates_m is None else check_candidates(rotor, candidates_m)
    modes = solve_modes(model, p0, n_modes + 1)  # one more than used: Nelson's check sees a close neighbour
    dphi = mode_shape_sensitivities(modes, only=range(n_modes))
    shapes, dshapes_dp, scale = _scaled_shapes(modes, x, dphi, n_modes)
    dp_du = float(p0[0]) * math.log(10.0) if spec.log_scale else 1.0
    freqs = modes.frequencies_hz[:n_modes].copy()
    sigma, basis = _sigma(freqs, sigma_hz, frequency_std_pct)
    names = applicable_extensions(rotor, model_name) if mechanisms is None else tuple(mechanisms)
    mechs, notes = [], []
    for name in names:
        if name not in EXTENSIONS:
            raise ModelError(f"unknown mechanism {name!r}; known: {', '.join(EXTENSIONS)}")
        try:
            mechs.append(_mechanism(rotor, model_name, opts, name, float(p0[0]), x, freqs, shapes, scale))
        except RotorIdError as err:
            notes.append(f"mechanism {name} left out: {err}")
    curve = np.linspace(0.0, rotor.shaft_length_m, N_CURVE)
    curve_shapes = (station_matrix(model, curve, p0) @ modes.shapes[:, :n_modes]) * scale
    return PlanData(
        rotor=rotor.name, model=model_name, parameter=spec, value=float(p0[0]), candidates_m=x,
        frequencies_hz=freqs, sigma_hz=sigma, sigma_basis=basis,
        df_du=frequency_sensitivities(modes)[:n_modes, 0] * dp_du, shapes=shapes, dshapes_du=dshapes_dp * dp_du,
        shape_std=float(shape_std), mechanisms=tuple(mechs), curve_m=curve, curve_shapes=curve_shapes, notes=tuple(notes),
    )
