"""What every core model is: parameters, options, and a differentiable FE model.

A model builder (one module per core model) turns a :class:`~rotor_id.geometry.Rotor`
into an :class:`FEModel`: global stiffness ``K(p)`` and mass ``M(p)`` built from
CasADi symbols ``p`` (one per :class:`~rotor_id.parameter.ParameterSpec`), compiled once into CasADi
functions for the matrices and their exact parameter derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..errors import ModelError
from ..fe.assembly import assemble
from ..fe.elements import DOFS_PER_NODE, TimoshenkoBeam
from ..fe.mesh import AxialMesh
from ..geometry import Rotor
from ..parameter import Parameters, ParameterSpec
from ..text import format_range, format_value
from .layout import shaft_node_positions
from .modifiers import AppliedExtensions
from .numeric import evaluate
from .options import ModelOptions

__all__ = ["ModelOptions", "FEModel", "ModelAssembly", "LayerPair"]


@dataclass(frozen=True)
class LayerPair:
    """One element of the branched model's core-shaft layer: the nodes it links and where it is.

    ``length_m`` may be a CasADi expression (when the core's faces move);
    ``s_left``, ``s_right`` are its ends in nominal stack fraction (0 at the
    core's left face, 1 at its right face).
    """

    shaft_nodes: tuple[int, int]
    core_nodes: tuple[int, int]
    length_m: Any
    s_left: float
    s_right: float


@dataclass
class ModelAssembly:
    """Mutable workspace of a model builder: nodes, elements, parameters.

    Builders add nodes and elements, then call :meth:`finish` with the
    :class:`~rotor_id.models.modifiers.AppliedExtensions` of the build (whose
    elements it adds). Node ``i`` of the shaft is global node ``i``; further
    beams (the branched model's core) get nodes appended after the shaft's.
    ``appended_positions`` are the actual positions of the appended nodes
    (floats, or CasADi expressions when they move with a parameter); the
    shaft's come from the modifiers (:func:`~rotor_id.models.layout.shaft_node_positions`).
    """

    rotor: Rotor
    options: ModelOptions
    mesh: AxialMesh
    parameters: list[ParameterSpec] = field(default_factory=list)
    symbols: list[ca.SX] = field(default_factory=list)
    elements: list[Any] = field(default_factory=list)
    shaft_beams: list[TimoshenkoBeam] = field(default_factory=list)
    core_beams: list[TimoshenkoBeam] = field(default_factory=list)
    node_x_m: list[float] = field(default_factory=list)
    node_groups: dict[str, tuple[int, ...]] = field(default_factory=dict)
    layer_pairs: list[LayerPair] = field(default_factory=list)
    appended_positions: list[Any] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.node_x_m:
            self.node_x_m = list(self.mesh.x_m)
            self.node_groups["shaft"] = tuple(range(self.mesh.n_nodes))

    def add_parameter(self, parameter: ParameterSpec) -> ca.SX:
        """Register a parameter and return its CasADi symbol."""
        if any(p.name == parameter.name for p in self.parameters):
            raise ModelError(f"parameter {parameter.name!r} is defined twice")
        sym = ca.SX.sym(parameter.name)
        self.parameters.append(parameter)
        self.symbols.append(sym)
        return sym

    def add_nodes(self, group: str, x_m: Sequence[float], positions: Sequence[Any] | None = None) -> tuple[int, ...]:
        """Append the nodes of a further beam at nominal positions ``x_m`` (m); ``positions``
        are their actual positions when they move with a parameter (CasADi expressions)."""
        start = len(self.node_x_m)
        self.appended_positions.extend([float(x) for x in x_m] if positions is None else list(positions))
        self.node_x_m.extend(float(x) for x in x_m)
        ids = tuple(range(start, start + len(x_m)))
        self.node_groups[group] = ids
        return ids

    def finish(self, name: str, expected_mass_kg: float, *, extensions: AppliedExtensions) -> "FEModel":
        """Add the extensions' elements, assemble and compile.

        ``expected_mass_kg`` is the mass carried at the parameters' defaults.
        """
        for complete in extensions.completions:
            self.elements.extend(complete(self))
        n_dof = DOFS_PER_NODE * len(self.node_x_m)
        k_sx, m_sx = assemble(self.elements, n_dof)
        p_sx = ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)
        if extensions.names:
            name = "+".join((name, *extensions.names))
        positions = shaft_node_positions(self.rotor, self.mesh, extensions.modifiers) + self.appended_positions
        moving = any(isinstance(v, ca.SX) for v in positions)
        return FEModel(
            name=name,
            rotor=self.rotor,
            options=self.options,
            parameters=tuple(self.parameters),
            mesh=self.mesh,
            node_x_m=np.array(self.node_x_m),
            node_groups=dict(self.node_groups),
            shaft_beams=tuple(self.shaft_beams),
            core_beams=tuple(self.core_beams),
            p_sx=p_sx,
            stiffness_sx=k_sx,
            mass_sx=m_sx,
            expected_mass_kg=float(expected_mass_kg),
            node_positions_sx=ca.vertcat(*[ca.SX(v) for v in positions]) if moving else None,
            elements=tuple(self.elements),
        )


@dataclass(frozen=True, eq=False)
class FEModel:
    """A built model: ``K(p)``, ``M(p)`` and their exact derivatives, for one rotor.

    Attributes
    ----------
    name: model name (``"branched"``, ...).
    rotor: the rotor it was built for.
    options: the :class:`ModelOptions` used.
    parameters: the free parameters, in the order of the vector ``p``.
    mesh: the shaft's axial mesh; shaft node ``i`` sits at ``mesh.x_m[i]``.
    node_x_m: axial position of every node (shaft first, then e.g. core), m.
    node_groups: node indices per beam, e.g. ``{"shaft": ..., "core": ...}``.
    shaft_beams: the shaft's elements, left to right (for shape interpolation).
    core_beams: the elements of a core beam with nodes of its own (the branched
        model's, node group ``"core"``), left to right; empty when the core shares
        the shaft's nodes or there is none.
    p_sx, stiffness_sx, mass_sx: the CasADi symbols and sparse symbolic matrices,
        for use inside a CasADi NLP.
    expected_mass_kg: the mass the model must carry (the rotor's, or the bare shaft's).
    node_positions_sx: the nodes' positions as CasADi expressions of ``p_sx`` when they
        move with a parameter (``core_position``, ``core_length``), else ``None``;
        ``node_x_m`` and ``mesh`` are then the nominal positions (see :meth:`node_positions_m`).
    elements: every element the matrices were assembled from (beams, discs, springs,
        layers), their properties floats or CasADi expressions of ``p_sx``; read by
        exporters (:mod:`rotor_id.export.ross`), never by the solvers.

    What it compiles once, in ``__post_init__`` (declared fields, not arguments: ``init=False,
    repr=False, compare=False``; ``dataclasses.fields(model)`` lists them; nothing changes after):
    the CasADi functions ``_values_fn`` (p -> K, M nonzeros), ``_jacobian_fn`` (their dense
    derivatives, (nnz, n_parameters) each), ``_active_jacobian_fn`` (the rows of those whose
    derivative is not structurally zero), ``_phi_fn`` (the beams' shear parameters and their
    derivatives), ``_positions_fn`` (node positions, or ``None`` when they do not move); the
    patterns ``_k_pattern``/``_m_pattern`` ((rows, cols) of K's and M's nonzeros, CasADi's order),
    their flat dense indices ``_k_flat``/``_m_flat``, their CSC structures ``_k_csc``/``_m_csc``
    ((order, indices, indptr): a sparse matrix from the nonzeros without SciPy's sort), the active
    entries ``_k_active``/``_m_active`` ((nonzero index, row, col)), and ``_shaft_dofs``. Caches that
    hold a model elsewhere key it by the object (it hashes by identity: ``eq=False``).
    """

    name: str
    rotor: Rotor
    options: ModelOptions
    parameters: tuple[ParameterSpec, ...]
    mesh: AxialMesh
    node_x_m: np.ndarray
    node_groups: dict[str, tuple[int, ...]]
    shaft_beams: tuple[TimoshenkoBeam, ...]
    p_sx: ca.SX
    stiffness_sx: ca.SX
    mass_sx: ca.SX
    expected_mass_kg: float
    core_beams: tuple[TimoshenkoBeam, ...] = ()
    node_positions_sx: ca.SX | None = None
    elements: tuple[Any, ...] = ()
    _values_fn: ca.Function = field(init=False, repr=False, compare=False)
    _jacobian_fn: ca.Function = field(init=False, repr=False, compare=False)
    _active_jacobian_fn: ca.Function = field(init=False, repr=False, compare=False)
    _phi_fn: ca.Function = field(init=False, repr=False, compare=False)
    _positions_fn: ca.Function | None = field(init=False, repr=False, compare=False)
    _k_pattern: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _m_pattern: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _k_flat: np.ndarray = field(init=False, repr=False, compare=False)
    _m_flat: np.ndarray = field(init=False, repr=False, compare=False)
    _k_csc: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _m_csc: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _k_active: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _m_active: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)
    _shaft_dofs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        p = self.p_sx
        k_nz, m_nz = self.stiffness_sx.nz[:], self.mass_sx.nz[:]
        phis = [b.shear_parameter for b in self.shaft_beams + self.core_beams]
        phi = ca.vertcat(*[v if isinstance(v, ca.SX) else ca.SX(v) for v in phis]) if phis else ca.SX(0, 1)
        object.__setattr__(self, "_values_fn", ca.Function("km_nz", [p], [k_nz, m_nz]))
        dk_nz, dm_nz = ca.jacobian(k_nz, p), ca.jacobian(m_nz, p)
        object.__setattr__(self, "_jacobian_fn", ca.Function("dkm_nz", [p], [ca.densify(dk_nz), ca.densify(dm_nz)]))
        object.__setattr__(self, "_phi_fn", ca.Function("phi", [p], [phi, ca.densify(ca.jacobian(phi, p))]))
        positions = self.node_positions_sx
        object.__setattr__(self, "_positions_fn", None if positions is None else ca.Function("x", [p], [positions]))
        object.__setattr__(self, "_k_pattern", tuple(np.asarray(a, dtype=np.int64) for a in self.stiffness_sx.sparsity().get_triplet()))
        object.__setattr__(self, "_m_pattern", tuple(np.asarray(a, dtype=np.int64) for a in self.mass_sx.sparsity().get_triplet()))
        object.__setattr__(self, "_k_csc", self._csc_structure(self._k_pattern))
        object.__setattr__(self, "_m_csc", self._csc_structure(self._m_pattern))
        shaft_dofs = DOFS_PER_NODE * np.asarray(self.node_groups["shaft"])
        shaft_dofs.flags.writeable = False
        object.__setattr__(self, "_shaft_dofs", shaft_dofs)
        n = self.n_dof  # each pattern's entries as indices into the flattened dense matrix
        object.__setattr__(self, "_k_flat", self._k_pattern[0] * n + self._k_pattern[1])
        object.__setattr__(self, "_m_flat", self._m_pattern[0] * n + self._m_pattern[1])
        # the nonzeros whose derivative is structurally nonzero for some parameter, their (row, column), and
        # their derivatives alone: the quadratic forms skip the rest
        actives = []
        for name, d_nz, (rows, cols) in (("_k_active", dk_nz, self._k_pattern), ("_m_active", dm_nz, self._m_pattern)):
            active = np.unique(np.asarray(d_nz.sparsity().get_triplet()[0], dtype=np.int64))
            object.__setattr__(self, name, (active, rows[active], cols[active]))
            actives.append(ca.densify(d_nz[active.tolist(), :]) if active.size else ca.SX(0, p.numel()))
        object.__setattr__(self, "_active_jacobian_fn", ca.Function("dkm_active", [p], actives))

    # --------------------------------------------------------------- sizes
    @property
    def n_dof(self) -> int:
        return int(self.stiffness_sx.size1())

    @property
    def n_parameters(self) -> int:
        return len(self.parameters)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    # ---------------------------------------------------------- parameters
    def make_params(self) -> Parameters:
        """A fresh :class:`~rotor_id.parameter.Parameters` set of this model (defaults, model bounds, all varied)."""
        return Parameters.from_specs(self.parameters)

    def default_values(self) -> np.ndarray:
        """The parameters' default values, shape (n_parameters,)."""
        return np.array([p.default for p in self.parameters], dtype=float)

    def check_values(self, values: Any = None) -> np.ndarray:
        """Validate a parameter vector (``None``: the defaults); returns a float array.

        Raises :class:`ModelError` naming the parameter that is non-finite or out of bounds.
        """
        if values is None:
            return self.default_values()
        p = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
        if p.size != self.n_parameters:
            names = ", ".join(self.parameter_names) or "none"
            raise ModelError(f"model {self.name!r} takes {self.n_parameters} parameter(s) ({names}), got {p.size}")
        for spec, v in zip(self.parameters, p):
            v = float(v)
            if not math.isfinite(v):
                raise ModelError(f"parameter {spec.name} must be finite, got {v!r}")
            if not spec.lower <= v <= spec.upper:
                raise ModelError(
                    f"parameter {spec.name} = {format_value(v, spec.unit)} is outside its bounds "
                    f"{format_range(spec.lower, spec.upper, spec.unit)} for rotor {self.rotor.name!r}"
                )
        return p

    # ------------------------------------------------------------ matrices
    def _dense(self, flat: np.ndarray, nz: np.ndarray) -> np.ndarray:
        """The dense (n_dof, n_dof) matrix with nonzeros ``nz`` at the flat indices ``flat`` (``_k_flat``, ``_m_flat``)."""
        n = self.n_dof
        out = np.zeros(n * n)
        out[flat] = nz  # a sparsity pattern lists each entry once
        return out.reshape(n, n)

    def _csc_structure(self, pattern: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(order, indices, indptr)``: the pattern's nonzeros in CSC order, their rows and the column pointers.

        Computed once per pattern: building from (data, indices, indptr) skips SciPy's per-call COO
        sort, which cost more than the sensitivities' products."""
        order = np.lexsort((pattern[0], pattern[1]))  # column-major, rows ascending within a column
        indptr = np.searchsorted(pattern[1][order], np.arange(self.n_dof + 1)).astype(np.int32)
        return order, pattern[0][order].astype(np.int32), indptr

    def _sparse(self, structure: tuple[np.ndarray, np.ndarray, np.ndarray], nz: np.ndarray) -> sp.csc_matrix:
        """The sparse (n_dof, n_dof) matrix with nonzeros ``nz`` (CasADi's order) of a pattern's CSC ``structure``."""
        order, indices, indptr = structure
        return sp.csc_matrix((np.asarray(nz, dtype=float)[order], indices, indptr), shape=(self.n_dof, self.n_dof))

    def sparse_matrices(self, values: Any = None) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Sparse ``(K, M)`` at the parameter values (SciPy CSC), SI units."""
        p = self.check_values(values)
        k_nz, m_nz = evaluate(self._values_fn, p)
        return self._sparse(self._k_csc, k_nz.ravel()), self._sparse(self._m_csc, m_nz.ravel())

    def sparse_matrix_derivatives(self, values: Any = None, parameters: Sequence[int] | None = None
                                  ) -> tuple[list[sp.csc_matrix], list[sp.csc_matrix]]:
        """Exact ``dK/dp_j``, ``dM/dp_j`` as lists of sparse matrices, one per parameter (``parameters``:
        those parameters' indices only, in that order; default all)."""
        p = self.check_values(values)
        if self.n_parameters == 0:
            return [], []
        dk, dm = evaluate(self._jacobian_fn, p)
        columns = range(self.n_parameters) if parameters is None else parameters
        return (
            [self._sparse(self._k_csc, dk[:, j]) for j in columns],
            [self._sparse(self._m_csc, dm[:, j]) for j in columns],
        )

    def derivative_quadratic_forms(self, values: Any, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``v^T (dK/dp_j) v`` and ``v^T (dM/dp_j) v`` for each column ``v`` of ``vectors``, each (n_parameters, n_vectors).

        Summed over the nonzeros of the patterns directly (no matrix is built): the products
        ``dK_rc v_r v_c`` of every listed entry (a pattern lists each entry once) whose derivative is not
        structurally zero (the entries of the parameters' elements alone: a quarter to a third of K's).
        """
        p = self.check_values(values)
        v = np.asarray(vectors, dtype=float)
        if self.n_parameters == 0:
            return np.zeros((0, v.shape[1])), np.zeros((0, v.shape[1]))
        dk, dm = evaluate(self._active_jacobian_fn, p)  # the entries with a derivative not structurally 0
        (_, kr, kc), (_, mr, mc) = self._k_active, self._m_active
        return dk.T @ (v[kr] * v[kc]), dm.T @ (v[mr] * v[mc])

    def matrices(self, values: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Dense ``(K, M)`` at the parameter values, each (n_dof, n_dof), SI units."""
        p = self.check_values(values)
        k_nz, m_nz = evaluate(self._values_fn, p)
        return self._dense(self._k_flat, k_nz.ravel()), self._dense(self._m_flat, m_nz.ravel())

    def matrix_derivatives(self, values: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Exact ``(dK/dp, dM/dp)``, each of shape (n_parameters, n_dof, n_dof)."""
        p = self.check_values(values)
        if self.n_parameters == 0:
            empty = np.zeros((0, self.n_dof, self.n_dof))
            return empty, empty.copy()
        dk, dm = evaluate(self._jacobian_fn, p)
        return (
            np.stack([self._dense(self._k_flat, dk[:, j]) for j in range(self.n_parameters)]),
            np.stack([self._dense(self._m_flat, dm[:, j]) for j in range(self.n_parameters)]),
        )

    def shaft_shear_parameters(self, values: Any = None) -> np.ndarray:
        """Shear parameter phi of each shaft element at the parameter values, shape (n_elements,)."""
        return self.shear_parameters(values, "shaft")[0]

    def all_shear_parameters(self, values: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Shear parameter phi of every beam element, the shaft's (:attr:`shaft_beams`) then the core's
        (:attr:`core_beams`), and its exact derivative: shapes (n_elements,) and (n_elements, n_parameters).

        One evaluation for both beams (through :func:`~rotor_id.models.numeric.evaluate`: the same
        numbers as calling the CasADi function, without its element-by-element conversion)."""
        p = self.check_values(values)
        fn = self._phi_fn
        dense = all(fn.nnz_out(i) == fn.numel_out(i) for i in range(fn.n_out()))
        phi, dphi = evaluate(fn, p) if dense else (np.array(a) for a in fn(p))
        phi = np.asarray(phi, dtype=float).ravel()
        return phi, np.asarray(dphi, dtype=float).reshape(phi.size, self.n_parameters)

    def shear_parameters(self, values: Any = None, beams: Literal["shaft", "core"] = "shaft") -> tuple[np.ndarray, np.ndarray]:
        """Shear parameter phi of each element of ``beams`` (:attr:`shaft_beams` or :attr:`core_beams`)
        and its exact derivative: shapes (n_elements,) and (n_elements, n_parameters)."""
        phi, dphi = self.all_shear_parameters(values)
        n_shaft = len(self.shaft_beams)
        rows = slice(0, n_shaft) if beams == "shaft" else slice(n_shaft, phi.size)
        return phi[rows], dphi[rows]

    def node_positions_m(self, values: Any = None) -> np.ndarray:
        """Axial position of every node at the parameter values, shape (n_nodes,), m.

        Differs from the nominal :attr:`node_x_m` only when the core's faces move.
        """
        p = self.check_values(values)
        if self.node_positions_sx is None:
            return self.node_x_m.copy()
        fn = self._positions_fn
        if fn.nnz_out(0) == fn.numel_out(0):
            return evaluate(fn, p)[0].ravel()
        return np.array(fn(p)).ravel()

    # ------------------------------------------------------------- physics
    def rigid_body_modes(self) -> np.ndarray:
        """Free-free rigid-body motions, shape (n_dof, 2): translation, rotation about x = 0."""
        r = np.zeros((self.n_dof, 2))
        r[0::2, 0] = 1.0
        r[0::2, 1] = self.node_x_m
        r[1::2, 1] = 1.0
        return r

    def total_mass_kg(self, values: Any = None) -> float:
        """Mass carried by the model, ``t^T M t`` for the unit rigid translation ``t``, kg."""
        _, m = self.matrices(values)
        t = self.rigid_body_modes()[:, 0]
        return float(t @ m @ t)

    def shaft_dofs(self) -> np.ndarray:
        """Global DOF indices of the shaft's deflections, in node order (a read-only array, built once)."""
        return self._shaft_dofs

    def __repr__(self) -> str:
        names = ", ".join(self.parameter_names) or "no parameters"
        return f"FEModel({self.name!r}, rotor={self.rotor.name!r}, {self.n_dof} DOFs, {names})"
