"""The amplitude sigma of measured mode shapes: the file's ``amplitude_std``, else a pooled estimate.

When a measured mode's rows give ``amplitude_std`` (``docs/formats.md``
section 3), that is its sigma. When they do not, the package estimates it
(never a silent constant) as follows.

**Estimator.** At a parameter value (the base fit's optimum, fitted to the
frequencies), for every measured mode ``i`` without ``amplitude_std``, with
amplitudes ``a_i`` at its ``n_i`` stations and the paired model mode's
deflection ``phi_i`` there:

1. the model shape is scaled onto the measured one by unweighted least
   squares, ``c_i = (a_i . phi_i) / (phi_i . phi_i)``, leaving the residual
   ``e_i = a_i - c_i phi_i``;
2. the mode is brought to a common scale by dividing by
   ``rho_i = |c_i| rms(phi_i)``, the RMS over its stations of the fitted shape
   ``c_i phi_i`` (the measured shape's projection onto the model's, which
   carries little of the noise);
3. the normalised residuals are pooled with their degrees of freedom::

       sigma_rel^2 = sum_i |e_i|^2 / rho_i^2  /  (sum_i (n_i - 1) - n_fitted)

   (``n_fitted``: parameters fitted to these same shapes, 0 at a base fit
   fitted to the frequencies only);
4. mode ``i``'s sigma, in its own scale and the same at each of its stations,
   is ``sigma_rel rho_i``.

The assumption: the amplitude noise is one fraction ``sigma_rel`` of each
mode's RMS amplitude over its stations, the same at every station. The
estimate includes whatever model discrepancy the shapes show at that
parameter value, so with it the shape part's chi-square at the base fit is
its degrees of freedom by construction: it weights the shapes against the
frequencies and cannot on its own test the model against the shapes.
Measured bias on model shape + Gaussian noise (an estimator check, not an
identification): ``tests/test_fit_shape_sigma.py`` (run with ``-s``).
Fewer than one degree of freedom is an :class:`InputError` asking for
``amplitude_std``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...measured import MeasuredShapes
from ..eigen import ModalResult
from .residual import station_shapes

__all__ = ["SIGMA_BASES", "AmplitudeSigma", "amplitude_sigma", "pooled_relative_sigma", "given_sigma", "estimated_sigma"]

#: ``shape_sigma_basis`` values: every mode's sigma from the file's ``amplitude_std``; every
#: mode's estimated at the frequency-only base fit; some of each; passed in by the caller
#: (``fit_rotor(..., shape_sigma=)``, e.g. the diagnosis's base estimate); the shapes' error budget's
#: total (``rotor_id.budget``: ``amplitude_std`` and the model's own error in the shapes).
SIGMA_BASES = ("amplitude_std", "estimated_at_frequency_fit", "mixed", "given", "budget")


def pooled_relative_sigma(
    amplitudes: Sequence[np.ndarray], model_shapes: Sequence[np.ndarray], *, n_fitted_parameters: int = 0
) -> tuple[float, np.ndarray, int]:
    """Steps 1-3 of the module docstring: ``(sigma_rel, rho (n_modes,), dof)``.

    ``amplitudes[i]`` and ``model_shapes[i]`` have shape (n_i,), one mode each.
    """
    total, rho, dof = 0.0, [], -int(n_fitted_parameters)
    for a, phi in zip(amplitudes, model_shapes):
        a, phi = np.asarray(a, float), np.asarray(phi, float)
        pp = float(phi @ phi)
        if not pp > 0:
            raise InputError("the model shape is zero at every station of a mode: no scale can be fitted", field="position_m")
        c = float(a @ phi) / pp
        r = abs(c) * np.sqrt(pp / phi.size)
        if not r > 0:
            raise InputError("a measured shape is orthogonal to its model shape: no common scale", field="amplitude")
        e = a - c * phi
        total += float(e @ e) / r**2
        rho.append(r)
        dof += a.size - 1
    if dof < 1:
        raise InputError(
            f"the amplitude sigma cannot be estimated from {dof} degree(s) of freedom "
            "(stations minus one per mode, minus fitted parameters): give amplitude_std in the shapes CSV",
            field="amplitude_std",
        )
    return float(np.sqrt(total / dof)), np.asarray(rho), dof


@dataclass(frozen=True, eq=False)
class AmplitudeSigma:
    """Per measured mode (``labels``), the amplitude sigma per station in the mode's own scale.

    ``estimated[i]``: whether mode ``labels[i]``'s sigma is the pooled estimate (else the
    file's ``amplitude_std``); ``relative_sigma`` and ``dof``: the estimate's sigma_rel
    and degrees of freedom (``None`` and 0 when no mode needed it).
    """

    labels: tuple[int, ...]
    values: tuple[np.ndarray, ...]
    estimated: tuple[bool, ...]
    relative_sigma: float | None
    dof: int

    def as_mapping(self) -> dict[int, np.ndarray]:
        """``{label: sigma (n_stations,)}``, as :func:`~rotor_id.modal.shapes.residual.shape_residuals` takes it."""
        return dict(zip(self.labels, self.values))


def amplitude_sigma(
    modes: ModalResult, shapes: MeasuredShapes, pairing: Mapping[int, int], *, n_fitted_parameters: int = 0
) -> AmplitudeSigma:
    """The sigma of each measured mode in ``pairing`` (label -> 0-based model mode), per the module docstring.

    ``modes`` are the model's at the parameter value of the estimate (the base fit's optimum).
    """
    used = [label for label in shapes.labels if label in pairing]
    missing = [label for label in used if not shapes.has_std(label)]
    rel, rho, dof = None, np.empty(0), 0
    if missing:
        amps = [shapes.for_mode(label)[1] for label in missing]
        phis = [station_shapes(modes, shapes.for_mode(label)[0], int(pairing[label]))[0] for label in missing]
        rel, rho, dof = pooled_relative_sigma(amps, phis, n_fitted_parameters=n_fitted_parameters)
    estimate = {label: np.full(shapes.for_mode(label)[1].size, rel * r) for label, r in zip(missing, rho)}
    values = tuple(estimate[label] if label in estimate else shapes.std_for_mode(label) for label in used)
    return AmplitudeSigma(tuple(used), values, tuple(label in estimate for label in used), rel, dof)


def given_sigma(shapes: MeasuredShapes, labels) -> dict[int, np.ndarray] | None:
    """The file's ``amplitude_std`` per label when every one of ``labels`` has it, else ``None``."""
    if not all(shapes.has_std(label) for label in labels):
        return None
    return {label: np.asarray(shapes.std_for_mode(label), float) for label in labels}


def estimated_sigma(modes: ModalResult, shapes: MeasuredShapes, pairing: Mapping[int, int]) -> tuple[dict[int, np.ndarray], str]:
    """:func:`amplitude_sigma` at ``modes`` (the frequency-only base fit's optimum) and its basis
    (:data:`SIGMA_BASES`). Modes whose file gives ``amplitude_std`` keep it; the others' sigma is the pooled estimate.
    """
    est = amplitude_sigma(modes, shapes, pairing, n_fitted_parameters=0)
    basis = "estimated_at_frequency_fit" if all(est.estimated) else "mixed"
    return est.as_mapping(), basis
