"""Model displacement at measurement stations: the matrix from DOFs to station deflections.

``docs/formats.md`` section 3: within the core's axial span (its end faces
included, so a ring's position, exactly at a core face, is on the core side)
the accelerometer sits on the laminated stack and measures the **core's**
deflection; elsewhere the **shaft's**. In a model whose core beam has nodes
of its own (the branched model, :attr:`FEModel.core_beams`) the core's
deflection is the core beam's; in the other models the core shares the
shaft's nodes and the shaft's interpolation is used there too (the two agree
at the nodes exactly; between nodes the unbranched model's core beam would
interpolate with its own shear parameter, a difference of the element's
discretisation order).

Each row of the station matrix ``S`` (n_stations, n_dof) holds the deflection
shape functions of the element containing the station (the Timoshenko
element's own, :meth:`TimoshenkoBeam.deflection_shape_functions`), so the
station deflections of mode shapes ``Phi`` are ``S @ Phi``. ``S`` depends on
the parameters through the elements' shear parameters phi (only between nodes:
at a node the shape functions are 1 and 0) and, where parameters move nodes
(a core's faces: ``core_position``, ``core_length``), through the nodes'
positions, at which the stations are located;
:func:`station_matrix_derivatives` gives ``dS/dp`` exactly (dN/dphi by
complex step, which is exact to rounding for these rational functions, times
CasADi's dphi/dp; where nodes move, by central differences of ``S``).

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> bar = build_model(Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),)), "shaft")
>>> s = station_matrix(bar, [0.0, 1.0])
>>> s.shape, round(float(s[0, 0]), 12), round(float(s[1, bar.n_dof - 2]), 12)
((2, 102), 1.0, 1.0)
"""

from __future__ import annotations

import weakref
from typing import Any, Literal, Sequence

import casadi as ca
import numpy as np

from ..errors import InputError
from ..fe.elements import TimoshenkoBeam, beam_deflection_shape_functions
from ..models.base import FEModel

__all__ = ["station_matrix", "station_matrix_derivatives", "surface_beams", "POSITION_TOLERANCE_M"]

#: A station this close outside the shaft's (or the core's) span is taken as on its end, m.
POSITION_TOLERANCE_M = 1e-9
_COMPLEX_STEP = 1e-30
_NODE_MOTION_STEP = 1e-6

Surface = Literal["measured", "shaft"]


def surface_beams(model: FEModel, positions_m: np.ndarray, surface: Surface = "measured", values: Any = None) -> np.ndarray:
    """Which beam each station lies on: ``"core"`` or ``"shaft"``, shape (n_stations,).

    ``surface="measured"`` applies the rule of formats.md section 3 (core beam
    within the closed core span when the model has one; the span where ``values``
    put the core's faces, default the nominal one); ``"shaft"`` gives the shaft everywhere.
    """
    x = np.asarray(positions_m, float)
    out = np.full(x.shape, "shaft", dtype=object)
    core = model.rotor.core
    if surface == "measured" and core is not None and model.core_beams:
        start, end = core.start_m, core.end_m
        if values is not None and model.node_positions_sx is not None:
            nodes = [n for b in model.core_beams for n in b.nodes]
            moved = model.node_positions_m(values)[nodes]
            start, end = float(moved.min()), float(moved.max())
        inside = (x >= start - POSITION_TOLERANCE_M) & (x <= end + POSITION_TOLERANCE_M)
        out[inside] = "core"
    return out


def _locate(node_x: np.ndarray, beams: tuple[TimoshenkoBeam, ...], x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Element index, local coordinate xi in [0, 1] and element length (m) of each position among
    ``beams`` (left to right), the nodes at ``node_x`` (m)."""
    left = np.array([node_x[b.nodes[0]] for b in beams])
    right = np.array([node_x[b.nodes[1]] for b in beams])
    elem = np.clip(np.searchsorted(left, x, side="right") - 1, 0, len(beams) - 1)
    length = right[elem] - left[elem]
    xi = np.clip((x - left[elem]) / length, 0.0, 1.0)
    return elem, xi, length


def _checked_positions(model: FEModel, positions_m: Any) -> np.ndarray:
    x = np.atleast_1d(np.asarray(positions_m, dtype=float)).ravel()
    length = float(model.mesh.x_m[-1])
    bad = ~np.isfinite(x) | (x < -POSITION_TOLERANCE_M) | (x > length + POSITION_TOLERANCE_M)
    if np.any(bad):
        raise InputError(
            f"station position {float(x[bad][0])!r} m lies off the shaft of rotor {model.rotor.name!r} (0 to {length!r} m)",
            field="position_m",
        )
    return x


#: Station matrices kept per model (weakly: they go with the model), the last few
#: (positions, parameter values, surface, derivative) each: a fit evaluates every mode's
#: stations at one parameter point, and its Jacobian at the same point again.
_CACHE: "weakref.WeakKeyDictionary[FEModel, dict]" = weakref.WeakKeyDictionary()
_CACHE_SIZE = 16


def _assemble(model: FEModel, positions_m: Any, values: Any, surface: Surface, derivative: bool,
              parameters: tuple[int, ...] | None = None) -> np.ndarray:
    """S (n_stations, n_dof), or dS/dp (n_parameters, n_stations, n_dof) when ``derivative``
    (``parameters``: those parameters' only, in that order).

    Cached per model by the positions, values and flags (a read-only array is returned).
    """
    x = _checked_positions(model, positions_m)
    p = np.asarray(model.default_values() if values is None else values, dtype=float).ravel()
    columns = tuple(range(model.n_parameters)) if parameters is None else tuple(int(j) for j in parameters)
    key = (x.tobytes(), p.tobytes(), surface, derivative, columns if derivative else None)
    per_model = _CACHE.setdefault(model, {})
    hit = per_model.get(key)
    if hit is not None:
        return hit
    if derivative and model.node_positions_sx is not None:
        out = _moving_node_derivatives(model, x, p, surface, columns)
    else:
        out = _station_rows(model, x, p, surface, derivative, columns)
    out.setflags(write=False)
    if len(per_model) >= _CACHE_SIZE:
        per_model.pop(next(iter(per_model)))
    per_model[key] = out
    return out


def _station_rows(model: FEModel, x: np.ndarray, p: np.ndarray, surface: Surface, derivative: bool,
                  columns: tuple[int, ...] = ()) -> np.ndarray:
    """S at ``p`` (the nodes where ``p`` puts them), or its derivative through the shear parameters
    (the parameters ``columns``, in that order)."""
    on = surface_beams(model, x, surface, p)
    node_x = model.node_positions_m(p)
    out = np.zeros((len(columns), x.size, model.n_dof) if derivative else (x.size, model.n_dof))
    for group, beams in (("shaft", model.shaft_beams), ("core", model.core_beams)):
        rows = np.flatnonzero(on == group)
        if rows.size == 0:
            continue
        phis, dphis = model.shear_parameters(p, group)
        elem, xi, lengths = _locate(node_x, beams, x[rows])
        phi = np.asarray(phis, float)[elem]
        dofs = np.array([list(beams[e].dofs()) for e in elem])  # (rows, 4)
        if derivative:
            dn = beam_deflection_shape_functions(xi, phi + 1j * _COMPLEX_STEP, lengths).imag / _COMPLEX_STEP
            dphi = np.asarray(dphis, float)[elem][:, list(columns)]  # (rows, n_columns)
            for k, row in enumerate(rows):
                out[:, row, dofs[k]] = np.outer(dphi[k], dn[k])
        else:
            out[rows[:, None], dofs] = beam_deflection_shape_functions(xi, phi, lengths)
    return out


#: Per model (weakly): the indices of the parameters that move some node.
_MOVING: "weakref.WeakKeyDictionary[FEModel, np.ndarray]" = weakref.WeakKeyDictionary()


def _moving_parameters(model: FEModel) -> np.ndarray:
    """Indices of the parameters on which some node's position depends (structurally nonzero
    d x_node / d p_j of ``node_positions_sx``), computed once per model."""
    if model not in _MOVING:
        jac = ca.jacobian(model.node_positions_sx, model.p_sx)
        _MOVING[model] = np.unique(np.asarray(jac.sparsity().get_triplet()[1], dtype=np.int64))
    return _MOVING[model]


def _moving_node_derivatives(model: FEModel, x: np.ndarray, p: np.ndarray, surface: Surface,
                             columns: tuple[int, ...]) -> np.ndarray:
    """dS/dp where parameters move nodes (a core's faces): for those parameters central differences of
    :func:`_station_rows`, step 1e-6 of each parameter's range (error O(step^2), about 1e-12 relative);
    for the others (S depends on them through the shear parameters alone) the exact derivative, as
    without moving nodes (a model with every mechanism at once has 19 parameters, of which 2 or 3
    move nodes)."""
    out = _station_rows(model, x, p, surface, True, columns)
    lower = np.array([s.lower for s in model.parameters])
    upper = np.array([s.upper for s in model.parameters])
    moving = set(_moving_parameters(model).tolist())
    for col, j in enumerate(columns):
        if j not in moving:
            continue
        h = _NODE_MOTION_STEP * (upper[j] - lower[j])
        hi, lo = p.copy(), p.copy()
        hi[j], lo[j] = min(p[j] + h, upper[j]), max(p[j] - h, lower[j])
        out[col] = (_station_rows(model, x, hi, surface, False) - _station_rows(model, x, lo, surface, False)) / (hi[j] - lo[j])
    return out


def station_matrix(model: FEModel, positions_m: Any, values: Any = None, *, surface: Surface = "measured") -> np.ndarray:
    """The matrix S mapping the DOFs to the deflection at each station, shape (n_stations, n_dof).

    ``values``: the parameters (default: the model's defaults); ``surface`` as
    in :func:`surface_beams`. Stations off the shaft are an :class:`InputError`.
    """
    return _assemble(model, positions_m, values, surface, derivative=False)


def station_matrix_derivatives(model: FEModel, positions_m: Any, values: Any = None, *, surface: Surface = "measured",
                               parameters: Sequence[int] | None = None) -> np.ndarray:
    """Exact dS/dp_j of :func:`station_matrix`, shape (n_parameters, n_stations, n_dof); zero at nodes.
    ``parameters``: the indices of the parameters wanted, in that order (default all; the first axis
    then has ``len(parameters)``)."""
    return _assemble(model, positions_m, values, surface, derivative=True,
                     parameters=None if parameters is None else tuple(parameters))
