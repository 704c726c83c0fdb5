"""A geometry error inside the drawing's stated tolerances is no cause.

A rotor file may state the standard uncertainty of its values (its ``[uncertainty]`` table,
``docs/formats.md`` section 4). A geometry-kind candidate of the diagnosis changes some of those
values (a shaft diameter, the core's position or length, the rings' mass); when every value it
moves changes by at most :data:`WITHIN_TOLERANCE_SD` of the file's stated standard uncertainty
for that value, the candidate is **within tolerance**: the drawing is allowed to be that wrong,
the candidate is not named as a cause and the decision is taken as if it had not been fitted
(:mod:`rotor_id.discrepancy.selection`). A value the candidate moves that the table does not
list has a tolerance of zero (any change exceeds it); a rotor without the table has no tolerance
to judge by, and the rule does not apply.

Each geometry mechanism's change, per value path (:mod:`rotor_id.value_paths`), SI units:

=======================  ======================================================  ==================================
mechanism                changed value                                          change
=======================  ======================================================  ==================================
shaft_diameter_<side>    ``shaft.segments.<i>.outer_diameter_m`` of each         ``(factor - 1) x d_i``
                         segment starting left of the core (ending right of it)
core_position            ``core.start_m``                                        ``core_offset_m``
core_length              ``core.length_m``                                       ``(factor - 1) x L_CH``
ring_mass                ``rings.<side>.mass_kg`` of each ring                   ``(factor - 1) x m_ring``
=======================  ======================================================  ==================================

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rot = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.4, 0.08),
...             ShaftSegment(0.3, 0.07)), Core(0.3, 0.4, 0.2, 50.0), uncertainty={"core.start_m": 2e-3})
>>> round(tolerance_sd(rot, "core_position", {"core_offset_m": 3e-3}), 6)
1.5
>>> tolerance_sd(rot, "core_length", {"core_length_factor": 1.01}) == float("inf")  # no tolerance stated
True

**The drawing free within its tolerances: the noise test with the table as a prior**
(:func:`tolerance_prior_test`). The rule above judges one candidate's fitted change along its own
paths; it cannot say that the data's misfit is what the *other* paths of the table, each inside its
tolerance, make together. On a clean exact-reference truth whose drawing was drawn from the table
(benchmarks/bench_detection_power.py, null ``geometry_in_tol``, 225IIP with shapes), the core's
length within 1.2 sd (its start held, so its centre moved by half that) raised the base chi-square
from about 33 to 53 through the **shapes** (the noise-free chi-square of a 1 sd length change is 10.6,
of 2 sd 40; of the frequencies alone 0.013: the budget's geometry part, carried by the frequencies
only, misses it); the noise test fired and a shaft diameter at 10-12 sd or a core shift (a path the
table does not list, so tolerance zero) absorbed it and was named. So the base model is tested as
the drawing is specified: every path ``j`` of the table free with a normal prior of its stated
standard uncertainty ``s_j``. Linearised at the base fit (whitened residual ``r``, the base
parameter's column ``J``, each path's central difference over ``+/- s_j`` on the model rebuilt on
the moved drawing, ``G[:, j]``, per standard uncertainty; over a halved step where the drawing refuses
``+/- s_j``, :data:`N_STEP_HALVINGS`):

    chi2_tol = min over (d, u) of |r + J d + G u|^2 + |u|^2

a generalised least-squares fit with covariance ``I + G G^T`` (the prior's rows add as many rows as
unknowns, so its dof are the base's). Under the null (the drawing within its table, the noise as
stated) it follows the chi-square law of the base's dof (exactly, in the linear model). It is one
omnibus sum: a drawing change of 4 sd along one path costs 16 spread over 35 dof, which it does not
notice (a core shifted by 5 % of its length, 0.96 mm, passed it through the core length at 3.8 sd).
So the drawing the fit needs is tested too: in the singular directions of ``G`` (re-profiled;
singular values ``s_i`` above :data:`DIRECTION_FLOOR`, ``z_i`` the residual's components there),
``chi2_tol = |r|^2 - sum z_i^2 s_i^2 / (1 + s_i^2)`` and the **drawing part**
``D = sum z_i^2 / (1 + s_i^2)``, which under the null follows the chi-square law of the number of
those directions, independent of the fit with the drawing free. The drawing explains the misfit
when both pass at ``ALPHA / 2`` (Bonferroni: at most ``ALPHA`` together under the null).

Both are omnibus tests: they ask whether *some* drawing within the table explains the data, not
whether a named mechanism explains it better. A left shaft 20 sd thicker than drawn moves the shapes
as the core's length at -2.5 sd (start held) does, and passes both. So where they pass, the chosen
cause (no mode set aside) must still beat this base by the **likelihood-ratio test with the same
prior** (:func:`candidate_lrt`: the candidate's own fit, linearised there, the drawing free within
the table in both; its added parameters as every likelihood-ratio test of the diagnosis counts
them, at ``ALPHA``), else the verdict is ``consistent``. That is the tolerance as a prior in the
likelihood-ratio test: the candidate is compared with the best drawing the table allows, not with
the drawing as stated. The test is made on the best candidate of a search, as every one of the
diagnosis's likelihood-ratio tests is, so its level is that of the search's other tests, not
``ALPHA`` exactly. The frequencies' sigma carries the budget's geometry
part already (its diagonal, :mod:`rotor_id.budget.geometry`); the test removes it
(``geometry_sigma_hz``), so that the geometry is counted once, with its correlations between modes
and its effect on the shapes. ``u`` at the optimum is the most probable drawing change, in stated
standard uncertainties per path (reported). Where the base fails this test too, the search goes on
as before and the rule above still holds for each geometry candidate.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ..budget.geometry import moved_drawings
from ..fit.evaluation import ModalEvaluator
from ..fit.single import EXTRA_PAIRING_MODES, fit_problem
from ..geometry import Rotor
from ..modal.eigen import solve_modes
from ..modal.shapes import Pairing, mac_pairing
from .statistics import ALPHA, lrt_p_value, noise_test

__all__ = ["WITHIN_TOLERANCE_SD", "value_changes", "tolerance_sd", "within_tolerance", "ToleranceTest",
           "tolerance_prior_test", "candidate_lrt"]

#: A fitted change of at most this many stated standard uncertainties lies within the drawing's tolerance
#: (two standard uncertainties: about the 95 % range of a normal tolerance).
WITHIN_TOLERANCE_SD = 2.0


def _side_indices(rotor: Rotor, side: str) -> list[int]:
    """Segments (0-based) the shaft-diameter mechanism of ``side`` scales (as models.extensions does)."""
    edges, core = rotor.segment_edges_m, rotor.core
    if side == "left":
        return [i for i in range(len(rotor.segments)) if edges[i] < core.start_m]
    return [i for i in range(len(rotor.segments)) if edges[i + 1] > core.end_m]


def value_changes(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> dict[str, float] | None:
    """Value path -> the change (SI) a geometry mechanism's fitted ``estimates`` make to the drawing
    (module table); ``None`` for a cause that is no geometry mechanism of the table."""
    if cause.startswith("shaft_diameter_") and rotor.core is not None:
        side = cause.rsplit("_", 1)[1]
        factor = float(estimates[f"shaft_diameter_factor_{side}"])
        return {f"shaft.segments.{i + 1}.outer_diameter_m": (factor - 1.0) * rotor.segments[i].outer_diameter_m
                for i in _side_indices(rotor, side)}
    if cause == "core_position" and rotor.core is not None:
        return {"core.start_m": float(estimates["core_offset_m"])}
    if cause == "core_length" and rotor.core is not None:
        return {"core.length_m": (float(estimates["core_length_factor"]) - 1.0) * rotor.core.length_m}
    if cause == "ring_mass":
        factor = float(estimates["ring_mass_factor"])
        return {f"rings.{r.side}.mass_kg": (factor - 1.0) * r.mass_kg for r in rotor.rings}
    return None


def tolerance_sd(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> float | None:
    """The largest |change| / stated standard uncertainty over the values ``cause`` moves (``inf``
    where a moved value has none stated); ``None`` when the rotor has no ``[uncertainty]`` table or
    ``cause`` is no geometry mechanism of the module table."""
    table = rotor.uncertainty_map
    changes = value_changes(rotor, cause, estimates) if table else None
    if not changes:
        return None
    ratios = []
    for path, change in changes.items():
        sd = table.get(path, 0.0)
        ratios.append(abs(change) / sd if sd > 0.0 else (0.0 if change == 0.0 else float("inf")))
    return max(ratios)


def within_tolerance(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> bool:
    """Whether ``cause``'s fitted change lies within :data:`WITHIN_TOLERANCE_SD` stated standard uncertainties."""
    sd = tolerance_sd(rotor, cause, estimates)
    return sd is not None and sd <= WITHIN_TOLERANCE_SD


# ----------------------------------------------------- the drawing free within its table (a prior)
#: A direction of the drawing whose one-sd change moves the whitened residual by less than this (after the
#: base parameters are re-profiled) is no direction the data see; it is left out of both parts.
DIRECTION_FLOOR = 1e-3


@dataclass(frozen=True)
class ToleranceTest:
    """The noise test of the base model with the drawing free within its ``[uncertainty]`` table (module docstring).

    ``chi2`` (the linearised generalised least-squares minimum), ``dof`` (the base's), ``p_value``
    (its upper-tail probability); ``drawing_chi2``, ``drawing_dof``, ``drawing_p_value``: the second
    part, whether the drawing that fit needs is within the table; ``change_sd``: path -> the most
    probable drawing change there, in stated standard uncertainties; ``base_chi2``: the base's
    chi-square with the same sigma (the frequencies' without the budget's geometry part), for comparison.
    """

    chi2: float
    dof: int
    p_value: float
    change_sd: tuple[tuple[str, float], ...]
    base_chi2: float
    drawing_chi2: float = 0.0
    drawing_dof: int = 0
    drawing_p_value: float = float("nan")
    #: the paths' whitened columns per standard uncertainty, (n_rows, n_paths), and the frequencies' sigma (Hz)
    #: they were whitened with: a candidate is tested against this base with the same (:func:`candidate_lrt`)
    columns: np.ndarray | None = field(default=None, repr=False, compare=False)
    sigma_hz: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def passes(self) -> bool:
        """Both parts pass at half :data:`~rotor_id.discrepancy.statistics.ALPHA` each (Bonferroni: the
        false-alarm rate of the two together stays at most ``ALPHA`` under the null)."""
        return bool(self.p_value >= 0.5 * ALPHA and (self.drawing_dof == 0 or self.drawing_p_value >= 0.5 * ALPHA))

    def note(self) -> str:
        top = sorted(self.change_sd, key=lambda kv: -abs(kv[1]))[:3]
        return (f"with the drawing free within its [uncertainty] table (a normal prior per path) the base model "
                f"passes the noise test: chi2 {self.chi2:.1f} on {self.dof} dof (p = {self.p_value:.3g}; "
                f"{self.base_chi2:.1f} with the drawing as stated), and the drawing it needs is within the table "
                f"(chi2 {self.drawing_chi2:.1f} on {self.drawing_dof} dof, p = {self.drawing_p_value:.3g}); most probable drawing change "
                + ", ".join(f"{path} {sd:+.2g} sd" for path, sd in top))


#: The secant of a path is taken over +/- its stated standard uncertainty, or, where the drawing refuses
#: that (a ring mass of 0 kg at an uncertainty of 100 %), over the largest of its halvings it accepts, this many.
N_STEP_HALVINGS = 3


def tolerance_prior_test(data, base_fit, geometry_sigma_hz: Sequence[float] | None = None) -> ToleranceTest | None:
    """The base model's noise test with the drawing free within the rotor's ``[uncertainty]`` table
    (module docstring); ``None`` without the table.

    ``data``: the :class:`~rotor_id.discrepancy.refit.DiagnosisData`; ``base_fit``: its base
    :class:`~rotor_id.fit.result.FitResult` (its values and pairing are the point of the
    linearisation); ``geometry_sigma_hz``: the budget's geometry part per mode (Hz, shape
    (n_modes,)) inside the frequencies' ``std_hz``, removed here (``None``: the sigma carries none).
    """
    table = data.rotor.uncertainty_map
    if not table:
        return None
    measured = data.measured
    if geometry_sigma_hz is not None:
        sigma = np.asarray(measured.std_hz, float)
        rest = sigma**2 - np.asarray(geometry_sigma_hz, float) ** 2
        measured = dataclasses.replace(measured, std_hz=np.sqrt(np.clip(rest, (0.1 * sigma) ** 2, None)))
    paths = list(table)
    base, u0 = _problem(data, data.model(), measured, base_fit.all_values, base_fit.pairing)
    r0, jac = base.residual(u0), base.jacobian(u0)
    cols = []
    for path in paths:
        step, up, down = moved_drawings(data.rotor, path, table[path], halvings=N_STEP_HALVINGS, who="the tolerance test")
        # the moved drawings' models from the diagnosis's cache (a study of one rotor builds them once)
        r_up, r_down = (pr.residual(u) for pr, u in (_problem(data, data.models.get(data.spec, m), measured,
                                                                base_fit.all_values, base_fit.pairing)
                                                       for m in (up, down)))
        cols.append((r_up - r_down) * (float(table[path]) / (2.0 * step)))  # per stated standard uncertainty
    g = np.column_stack(cols)
    return dataclasses.replace(_prior_test(r0, jac, g, paths, int(base_fit.dof)), columns=g,
                               sigma_hz=np.asarray(measured.std_hz, float))


def _problem(data, model, measured, values: Sequence[float], pairing, free: Sequence[str] | None = None):
    """The whitened residual problem of ``model`` on ``measured`` (and the data's shapes) at ``values``
    (SI, every model parameter), paired as ``pairing``, varying ``free`` (default all); and that point."""
    params = model.make_params()
    for name, value in zip(model.parameter_names, values):
        params[name].set(value=float(value), vary=free is None or name in free)
    u0 = np.array([p.to_internal(params[p.name].value) for p in model.parameters if params[p.name].vary])
    n_modes = max(len(measured), max(pairing.model_modes) + 1) + EXTRA_PAIRING_MODES
    fixed = {p.name: p.value for p in params.values() if not p.vary}
    return fit_problem(model, measured, params, pairing, ModalEvaluator(model, n_modes, params.varied, fixed),
                       shapes=data.shapes, shape_sigma=data.shape_sigma), u0


def candidate_lrt(data, test: ToleranceTest, candidate) -> float:
    """The likelihood-ratio p-value of ``candidate`` (a :class:`~rotor_id.discrepancy.refit.CandidateFit`
    with no mode set aside) against the base with the drawing free within its table (``test``): both
    with the same prior (module docstring), linearised at each one's fit, the candidate's paths'
    columns the base's (the drawing's effect is linear over its tolerances); its added parameters
    counted as :func:`~rotor_id.discrepancy.statistics.lrt_p_value` counts them (chi-bar-square on a bound)."""
    measured = dataclasses.replace(data.measured, std_hz=test.sigma_hz)
    extensions = tuple(n for n in candidate.forms)
    model = data.model(extensions)
    values = np.asarray(candidate.all_values, float)
    if data.shapes is not None:
        modes = solve_modes(model, values, max(data.places) + 1 + EXTRA_PAIRING_MODES)
        pairing = mac_pairing(modes, measured, data.shapes)
    else:
        pairing = Pairing("given", tuple(data.places))
    problem, u0 = _problem(data, model, measured, values, pairing, tuple(candidate.estimates))
    r, jac = problem.residual(u0), problem.jacobian(u0)
    chi2 = _prior_test(r, jac, test.columns, [p for p, _ in test.change_sd], int(candidate.dof)).chi2
    return lrt_p_value(test.chi2 - chi2, n_interior=candidate.n_interior, n_bounded=candidate.n_bounded,
                       rho=candidate.rho_bounded)


def _prior_test(r0: np.ndarray, jac: np.ndarray, g: np.ndarray, paths: Sequence[str], dof: int) -> ToleranceTest:
    """The two parts of the test (module docstring) from the whitened residual ``r0`` (n,), the base
    parameters' columns ``jac`` (n, k) and the paths' ``g`` (n, p), per standard uncertainty."""
    q = np.linalg.qr(jac)[0]  # the base parameters re-profiled: everything orthogonal to their columns
    r = r0 - q @ (q.T @ r0)
    u, sv, vt = np.linalg.svd(g - q @ (q.T @ g), full_matrices=False)
    keep = sv > DIRECTION_FLOOR
    u, sv, vt = u[:, keep], sv[keep], vt[keep]
    z = u.T @ r
    chi2 = float(r @ r - np.sum(z**2 * sv**2 / (1.0 + sv**2)))
    drawing = float(np.sum(z**2 / (1.0 + sv**2)))
    change = -vt.T @ (sv / (1.0 + sv**2) * z)  # the u of min |r + G u|^2 + |u|^2: -(G^T G + I)^-1 G^T r, in sd
    return ToleranceTest(chi2, dof, noise_test(chi2, dof), tuple(zip(paths, (float(v) for v in change))),
                         float(r0 @ r0), drawing, int(keep.sum()), noise_test(drawing, int(keep.sum())))
