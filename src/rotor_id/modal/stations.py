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

Nothing is kept between calls of :func:`station_matrix`: a caller that asks at one point again keeps
a :class:`StationsAt` (the matrices of one model at one parameter point, each built once, the shear
parameters and node positions evaluated once for all of them) or a :class:`StationStore` (the last
few points'; a fit's evaluator owns one, which its shape residual, the residual's Jacobian and its MAC
pairing share).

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

__all__ = ["StationStore", "StationsAt", "station_matrix", "station_matrix_derivatives", "surface_beams", "POSITION_TOLERANCE_M"]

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
    nodes = None if values is None or model.node_positions_sx is None else model.node_positions_m(values)
    return _surface_beams(model, np.asarray(positions_m, float), surface, nodes)


def _surface_beams(model: FEModel, x: np.ndarray, surface: Surface, node_x: np.ndarray | None) -> np.ndarray:
    """:func:`surface_beams` with the nodes where the parameter values put them (``None``: nominal)."""
    out = np.full(x.shape, "shaft", dtype=object)
    core = model.rotor.core
    if surface == "measured" and core is not None and model.core_beams:
        start, end = core.start_m, core.end_m
        if node_x is not None:
            moved = node_x[[n for b in model.core_beams for n in b.nodes]]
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


class StationsAt:
    """The station matrices of one model at one parameter point, each built once and then shared.

    What a station matrix depends on is the model, the stations and the parameter values alone: a
    shape residual asks for every measured mode's stations (usually the same for all modes), its
    Jacobian for their derivatives, and a MAC pairing at the same point for the same matrices
    again. The caller owns this object (one per point: :class:`StationStore` keeps a fit's last
    few), so nothing is kept between callers. The shear parameters and the node positions at the
    point are evaluated once, for every matrix asked of it. ``built`` counts the matrices and
    derivative arrays computed, ``requests`` the matrices asked for (a request that finds one
    already built costs a dictionary look-up). Returned arrays are read-only.
    """

    def __init__(self, model: FEModel, values: Any = None) -> None:
        p = np.array(model.default_values() if values is None else values, dtype=float).ravel()
        p.setflags(write=False)
        self.model, self.values = model, p
        self._shear: tuple[np.ndarray, np.ndarray] | None = None
        self._nodes: np.ndarray | None = None
        self._built: dict[tuple, np.ndarray] = {}
        self.built = 0
        self.requests = 0

    def _shear_parameters(self) -> tuple[np.ndarray, np.ndarray]:
        if self._shear is None:
            self._shear = self.model.all_shear_parameters(self.values)
        return self._shear

    def _node_positions(self) -> np.ndarray:
        if self._nodes is None:
            self._nodes = self.model.node_positions_m(self.values)
        return self._nodes

    def _get(self, positions_m: Any, surface: Surface, derivative: bool, columns: tuple[int, ...] | None) -> np.ndarray:
        x = np.atleast_1d(np.asarray(positions_m, dtype=float)).ravel()
        key = (x.tobytes(), surface, derivative, columns)
        self.requests += 1
        hit = self._built.get(key)
        if hit is not None:
            return hit
        x = _checked_positions(self.model, x)
        if derivative and self.model.node_positions_sx is not None:
            out = self._moving_node_derivatives(x, surface, columns)
        else:
            out = self._rows(x, surface, derivative, columns or ())
        out.setflags(write=False)
        self._built[key] = out
        self.built += 1
        return out

    def matrix(self, positions_m: Any, surface: Surface = "measured") -> np.ndarray:
        """S (n_stations, n_dof) at this point (:func:`station_matrix`)."""
        return self._get(positions_m, surface, False, None)

    def derivatives(self, positions_m: Any, surface: Surface = "measured",
                    parameters: Sequence[int] | None = None) -> np.ndarray:
        """dS/dp (n_parameters, n_stations, n_dof) at this point (:func:`station_matrix_derivatives`)."""
        columns = tuple(range(self.model.n_parameters)) if parameters is None else tuple(int(j) for j in parameters)
        return self._get(positions_m, surface, True, columns)

    def _rows(self, x: np.ndarray, surface: Surface, derivative: bool, columns: tuple[int, ...]) -> np.ndarray:
        """S at this point (the nodes where its values put them), or its derivative through the shear
        parameters (the parameters ``columns``, in that order)."""
        model = self.model
        node_x = self._node_positions()
        on = _surface_beams(model, x, surface, node_x if model.node_positions_sx is not None else None)
        phi_all, dphi_all = self._shear_parameters()
        n_shaft = len(model.shaft_beams)
        out = np.zeros((len(columns), x.size, model.n_dof) if derivative else (x.size, model.n_dof))
        for group, beams, first in (("shaft", model.shaft_beams, 0), ("core", model.core_beams, n_shaft)):
            rows = np.flatnonzero(on == group)
            if rows.size == 0:
                continue
            elem, xi, lengths = _locate(node_x, beams, x[rows])
            phi = phi_all[first + elem]
            dofs = np.array([list(beams[e].dofs()) for e in elem])  # (rows, 4)
            if derivative:
                dn = beam_deflection_shape_functions(xi, phi + 1j * _COMPLEX_STEP, lengths).imag / _COMPLEX_STEP
                dphi = dphi_all[first + elem][:, list(columns)]  # (rows, n_columns)
                for k, row in enumerate(rows):
                    out[:, row, dofs[k]] = np.outer(dphi[k], dn[k])
            else:
                out[rows[:, None], dofs] = beam_deflection_shape_functions(xi, phi, lengths)
        return out

    def _moving_node_derivatives(self, x: np.ndarray, surface: Surface, columns: tuple[int, ...]) -> np.ndarray:
        """dS/dp where parameters move nodes (a core's faces): for those parameters central differences of
        S, step 1e-6 of each parameter's range (error O(step^2), about 1e-12 relative); for the others
        (S depends on them through the shear parameters alone) the exact derivative, as without moving
        nodes (a model with every mechanism at once has 19 parameters, of which 2 or 3 move nodes)."""
        model, p = self.model, self.values
        out = self._rows(x, surface, True, columns)
        lower = np.array([s.lower for s in model.parameters])
        upper = np.array([s.upper for s in model.parameters])
        moving = set(_moving_parameters(model).tolist())
        for col, j in enumerate(columns):
            if j not in moving:
                continue
            h = _NODE_MOTION_STEP * (upper[j] - lower[j])
            hi, lo = p.copy(), p.copy()
            hi[j], lo[j] = min(p[j] + h, upper[j]), max(p[j] - h, lower[j])
            out[col] = (StationsAt(model, hi)._rows(x, surface, False, ()) -
                        StationsAt(model, lo)._rows(x, surface, False, ())) / (hi[j] - lo[j])
        return out


class StationStore:
    """The :class:`StationsAt` of the last ``size`` parameter points, of any models, made on request.

    Owned by its caller (a fit's :class:`~rotor_id.fit.evaluation.ModalEvaluator` holds one, shared by
    its shape block and its MAC pairing), never module-wide: the residual, the Jacobian's columns and
    the pairing at one point then build each station matrix once. ``points`` counts the points made.
    Pickled (to a worker) it arrives empty.
    """

    def __init__(self, size: int = 8) -> None:
        if int(size) < 1:
            raise ValueError(f"a station store keeps at least one point, got size {size!r}")
        self.size = int(size)
        self._points: dict[tuple[int, bytes], StationsAt] = {}
        self.points = 0

    def at(self, model: FEModel, values: Any) -> StationsAt:
        """The station matrices of ``model`` at ``values`` (made if not among the last ``size`` points)."""
        p = np.asarray(values, dtype=float).ravel()
        key = (id(model), p.tobytes())
        hit = self._points.get(key)
        if hit is not None and hit.model is model:
            return hit
        if len(self._points) >= self.size:
            self._points.pop(next(iter(self._points)))
        made = self._points[key] = StationsAt(model, p)
        self.points += 1
        return made

    def __reduce__(self):
        return (StationStore, (self.size,))


#: Per model (weakly): the indices of the parameters that move some node.
_MOVING: "weakref.WeakKeyDictionary[FEModel, np.ndarray]" = weakref.WeakKeyDictionary()


def _moving_parameters(model: FEModel) -> np.ndarray:
    """Indices of the parameters on which some node's position depends (structurally nonzero
    d x_node / d p_j of ``node_positions_sx``), computed once per model."""
    if model not in _MOVING:
        jac = ca.jacobian(model.node_positions_sx, model.p_sx)
        _MOVING[model] = np.unique(np.asarray(jac.sparsity().get_triplet()[1], dtype=np.int64))
    return _MOVING[model]


def station_matrix(model: FEModel, positions_m: Any, values: Any = None, *, surface: Surface = "measured") -> np.ndarray:
    """The matrix S mapping the DOFs to the deflection at each station, shape (n_stations, n_dof).

    ``values``: the parameters (default: the model's defaults); ``surface`` as
    in :func:`surface_beams`. Stations off the shaft are an :class:`InputError`. Built afresh
    (a caller asking again at the same point keeps a :class:`StationsAt`).
    """
    return StationsAt(model, values).matrix(positions_m, surface)


def station_matrix_derivatives(model: FEModel, positions_m: Any, values: Any = None, *, surface: Surface = "measured",
                               parameters: Sequence[int] | None = None) -> np.ndarray:
    """Exact dS/dp_j of :func:`station_matrix`, shape (n_parameters, n_stations, n_dof); zero at nodes.
    ``parameters``: the indices of the parameters wanted, in that order (default all; the first axis
    then has ``len(parameters)``)."""
    return StationsAt(model, values).derivatives(positions_m, surface, parameters)
