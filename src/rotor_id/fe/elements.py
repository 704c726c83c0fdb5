"""Finite elements for planar bending of a rotor: each element kind owns its matrices.

Every node carries two degrees of freedom, the lateral deflection ``w`` (m) and
the section rotation ``theta`` (rad), in that order: node ``n`` owns global
DOFs ``2n`` and ``2n + 1``. Element properties may be floats or CasADi
expressions; the matrices come out as NumPy arrays for floats and as CasADi
``SX`` otherwise, so the same code builds numeric and differentiable models.

>>> beam = TimoshenkoBeam(nodes=(0, 1), length_m=1.0, bending_stiffness_n_m2=1.0,
...                       shear_stiffness_n=None, mass_per_length_kg_m=420.0,
...                       rotary_inertia_per_length_kg_m=0.0)
>>> beam.mass_matrix()[0].round(6).tolist()      # Euler-Bernoulli consistent mass row: 156, 22L, 54, -13L
[156.0, 22.0, 54.0, -13.0]
>>> beam.stiffness_matrix()[1].tolist()
[6.0, 4.0, -6.0, 2.0]
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Literal, Sequence

import casadi as ca
import numpy as np

__all__ = [
    "DOFS_PER_NODE",
    "node_dofs",
    "TimoshenkoBeam",
    "RigidDisc",
    "ArmedBeam",
    "TranslationalSpring",
    "RotationalSpring",
    "ElasticLayer",
    "RotationalLayer",
    "LAYER_FORMS",
    "LayerForm",
    "as_matrix",
]

DOFS_PER_NODE = 2


def node_dofs(node: int) -> tuple[int, int]:
    """Global DOF indices ``(w, theta)`` of a node."""
    return (DOFS_PER_NODE * node, DOFS_PER_NODE * node + 1)


def _is_symbolic(value: Any) -> bool:
    return isinstance(value, (ca.SX, ca.MX, ca.DM))


def as_matrix(entries: Sequence[Sequence[Any]]) -> np.ndarray | ca.SX:
    """Nested lists of scalars -> NumPy array (all numeric) or CasADi ``SX``."""
    if any(_is_symbolic(v) for row in entries for v in row):
        return ca.vertcat(*[ca.horzcat(*[ca.SX(v) if not _is_symbolic(v) else v for v in row]) for row in entries])
    return np.array(entries, dtype=float)


@dataclass(frozen=True)
class TimoshenkoBeam:
    """Two-node planar Timoshenko beam with consistent mass and rotary inertia.

    Interdependent interpolation (Friedman & Kosmatka 1993, Comput. Struct.
    47:473): cubic deflection and quadratic rotation coupled through the shear
    parameter ``phi = 12 EI / (kappa G A L^2)``; the stiffness matrix is exact
    for a uniform beam in statics, and the mass matrix is consistent with the
    same shape functions. ``shear_stiffness_n=None`` gives Euler-Bernoulli
    (``phi = 0``); ``rotary_inertia_per_length_kg_m=0`` drops rotary inertia.

    Attributes
    ----------
    nodes: global node indices (left, right).
    length_m: element length L, m.
    bending_stiffness_n_m2: EI, N m^2.
    shear_stiffness_n: kappa G A, N, or ``None`` for no shear deformation.
    mass_per_length_kg_m: rho A, kg/m.
    rotary_inertia_per_length_kg_m: rho I (diametral), kg m.
    """

    nodes: tuple[int, int]
    length_m: float
    bending_stiffness_n_m2: Any
    shear_stiffness_n: Any | None
    mass_per_length_kg_m: Any
    rotary_inertia_per_length_kg_m: Any = 0.0

    def dofs(self) -> tuple[int, ...]:
        return node_dofs(self.nodes[0]) + node_dofs(self.nodes[1])

    @property
    def shear_parameter(self) -> Any:
        """phi = 12 EI / (kappa G A L^2), dimensionless (0 without shear deformation)."""
        if self.shear_stiffness_n is None:
            return 0.0
        return 12.0 * self.bending_stiffness_n_m2 / (self.shear_stiffness_n * self.length_m**2)

    def _template_args(self) -> list[Any]:
        return [self.length_m, self.bending_stiffness_n_m2, self.shear_parameter,
                self.mass_per_length_kg_m, self.rotary_inertia_per_length_kg_m]

    def matrices(self) -> tuple[np.ndarray | ca.SX, np.ndarray | ca.SX]:
        """(stiffness, mass), both 4x4: NumPy for numeric properties, CasADi SX otherwise."""
        args = self._template_args()
        if any(_is_symbolic(a) for a in args):
            return _beam_template()(*args)
        k, m = _numeric_beam_matrices(tuple(float(a) for a in args))
        return k.copy(), m.copy()

    def stiffness_matrix(self) -> np.ndarray | ca.SX:
        """4x4 stiffness on (w1, theta1, w2, theta2), N/m, N, N m/rad."""
        return self.matrices()[0]

    def mass_matrix(self) -> np.ndarray | ca.SX:
        """4x4 consistent mass on (w1, theta1, w2, theta2), kg, kg m, kg m^2."""
        return self.matrices()[1]

    def deflection_shape_functions(self, xi: np.ndarray, phi: float) -> np.ndarray:
        """Deflection shape functions at ``xi = (x - x_left)/L``, shape (len(xi), 4).

        ``phi`` is the numeric shear parameter (pass :attr:`shear_parameter`
        evaluated at the model's parameter values).
        """
        return beam_deflection_shape_functions(np.asarray(xi, dtype=float), phi, self.length_m)


def beam_deflection_shape_functions(xi: np.ndarray, phi: Any, length_m: Any) -> np.ndarray:
    """Timoshenko deflection shape functions on (w1, theta1, w2, theta2), shape (..., 4).

    ``xi = (x - x_left)/L`` in [0, 1]; ``phi`` the shear parameter and ``length_m`` the
    element length, scalars or arrays broadcasting with ``xi`` (one entry per station, so a
    whole station matrix is one call); ``phi`` may be complex (complex-step derivatives).
    """
    L, s = length_m, 1.0 / (1.0 + phi)
    n1 = s * (1 - 3 * xi**2 + 2 * xi**3 + phi * (1 - xi))
    n2 = s * L * (xi - 2 * xi**2 + xi**3 + 0.5 * phi * (xi - xi**2))
    n3 = s * (3 * xi**2 - 2 * xi**3 + phi * xi)
    n4 = s * L * (-(xi**2) + xi**3 + 0.5 * phi * (-xi + xi**2))
    return np.stack(np.broadcast_arrays(n1, n2, n3, n4), axis=-1)


def _beam_stiffness_entries(L: Any, ei: Any, phi: Any) -> list[list[Any]]:
    """Timoshenko stiffness on (w1, theta1, w2, theta2), floats or CasADi expressions."""
    c = ei / (L**3 * (1.0 + phi))
    a, b = (4.0 + phi) * L**2, (2.0 - phi) * L**2
    return [
        [12.0 * c, 6.0 * L * c, -12.0 * c, 6.0 * L * c],
        [6.0 * L * c, a * c, -6.0 * L * c, b * c],
        [-12.0 * c, -6.0 * L * c, 12.0 * c, -6.0 * L * c],
        [6.0 * L * c, b * c, -6.0 * L * c, a * c],
    ]


def _beam_mass_entries(L: Any, phi: Any, mu: Any, j: Any) -> list[list[Any]]:
    """Consistent translational (mu = rho A) plus rotary (j = rho I) mass for the same interpolation."""
    d = (1.0 + phi) ** 2
    t = mu * L / d
    m1 = (13.0 / 35.0 + 7.0 / 10.0 * phi + phi**2 / 3.0) * t
    m2 = (11.0 / 210.0 + 11.0 / 120.0 * phi + phi**2 / 24.0) * L * t
    m3 = (9.0 / 70.0 + 3.0 / 10.0 * phi + phi**2 / 6.0) * t
    m4 = (13.0 / 420.0 + 3.0 / 40.0 * phi + phi**2 / 24.0) * L * t
    m5 = (1.0 / 105.0 + phi / 60.0 + phi**2 / 120.0) * L**2 * t
    m6 = (1.0 / 140.0 + phi / 60.0 + phi**2 / 120.0) * L**2 * t
    r = j / (L * d)
    r1 = 6.0 / 5.0 * r
    r2 = (1.0 / 10.0 - phi / 2.0) * L * r
    r3 = (2.0 / 15.0 + phi / 6.0 + phi**2 / 3.0) * L**2 * r
    r4 = (-1.0 / 30.0 - phi / 6.0 + phi**2 / 6.0) * L**2 * r
    return [
        [m1 + r1, m2 + r2, m3 - r1, -m4 + r2],
        [m2 + r2, m5 + r3, m4 - r2, -m6 + r4],
        [m3 - r1, m4 - r2, m1 + r1, -m2 - r2],
        [-m4 + r2, -m6 + r4, -m2 - r2, m5 + r3],
    ]


@functools.lru_cache(maxsize=4096)
def _numeric_beam_matrices(args: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_beam_template` at numeric ``(L, EI, phi, rho A, rho I)``, read-only (callers get copies).

    A mesh repeats its elements (equal lengths over a section) and a diagnosis or a Monte-Carlo study
    rebuilds the same rotor's shaft many times: the same call to the same Function gives the same
    floats, so each distinct element is evaluated once (the last 4096 kept).
    """
    k, m = (np.array(v) for v in _beam_template()(*args))
    k.flags.writeable = m.flags.writeable = False
    return k, m


@functools.cache
def _beam_template() -> ca.Function:
    """The beam's matrices as one CasADi Function of (L, EI, phi, rho A, rho I).

    Building each element's matrices by calling this once is far cheaper than
    composing them from scalar symbolic operations element by element.
    """
    L, ei, phi, mu, j = (ca.SX.sym(n) for n in ("L", "EI", "phi", "mu", "j"))
    k = as_matrix(_beam_stiffness_entries(L, ei, phi))
    m = as_matrix(_beam_mass_entries(L, phi, mu, j))
    return ca.Function("timoshenko_beam", [L, ei, phi, mu, j], [k, m])


@dataclass(frozen=True)
class RigidDisc:
    """A rigid body held by one node, its centre of gravity ``offset_m`` along the axis.

    The body's CG moves by ``w + offset * theta``, so the 2x2 mass matrix on
    (w, theta) is ``[[m, m e], [m e, m e^2 + I_d]]`` with ``I_d`` the
    diametral inertia about the body's own CG. ``polar_inertia_kg_m2`` (about the
    shaft axis) does not enter the planar, non-rotating matrices; it is carried for
    exporters to rotating-rotor codes (gyroscopic effects).
    """

    node: int
    mass_kg: Any
    diametral_inertia_kg_m2: Any = 0.0
    offset_m: float = 0.0
    polar_inertia_kg_m2: Any = 0.0

    def dofs(self) -> tuple[int, ...]:
        return node_dofs(self.node)

    def mass_matrix(self) -> np.ndarray | ca.SX:
        """2x2 mass on (w, theta): kg, kg m, kg m^2."""
        m, e, i_d = self.mass_kg, self.offset_m, self.diametral_inertia_kg_m2
        return as_matrix([[m, m * e], [m * e, m * e * e + i_d]])

    def matrices(self) -> tuple[None, np.ndarray | ca.SX]:
        return None, self.mass_matrix()


@dataclass(frozen=True)
class ArmedBeam:
    """A :class:`TimoshenkoBeam` one end of which is held by another node through a rigid arm.

    End ``end`` (0 left, 1 right) of ``beam`` sits ``arm_m`` along the axis from node ``holder``
    (signed: ``x_end - x_holder``) and moves with it as a rigid body: ``w_end = w_h + arm theta_h``,
    ``theta_end = theta_h``. The matrices are ``T^T K T`` with that map ``T``; ``arm_m = 0`` gives
    the beam itself with the node renamed. DOF order: the beam's, the held end's node replaced
    by ``holder``.
    """

    beam: TimoshenkoBeam
    end: int
    holder: int
    arm_m: float

    def dofs(self) -> tuple[int, ...]:
        nodes = list(self.beam.nodes)
        nodes[self.end] = self.holder
        return node_dofs(nodes[0]) + node_dofs(nodes[1])

    def _arm_map(self) -> np.ndarray:
        t = np.eye(4)
        t[2 * self.end, 2 * self.end + 1] = self.arm_m
        return t

    def matrices(self) -> tuple[np.ndarray | ca.SX, np.ndarray | ca.SX]:
        k, m = self.beam.matrices()
        t = self._arm_map()
        if _is_symbolic(k) or _is_symbolic(m):
            td = ca.DM(t)
            return ca.mtimes(td.T, ca.mtimes(ca.SX(k), td)), ca.mtimes(td.T, ca.mtimes(ca.SX(m), td))
        return t.T @ k @ t, t.T @ m @ t


@dataclass(frozen=True)
class _TwoNodeSpring:
    node_a: int
    node_b: int
    stiffness: Any
    _component = 0  # 0: w, 1: theta

    def dofs(self) -> tuple[int, ...]:
        return (node_dofs(self.node_a)[self._component], node_dofs(self.node_b)[self._component])

    def stiffness_matrix(self) -> np.ndarray | ca.SX:
        k = self.stiffness
        return k * ca.DM(_SPRING_PATTERN) if _is_symbolic(k) else float(k) * _SPRING_PATTERN

    def matrices(self) -> tuple[np.ndarray | ca.SX, None]:
        return self.stiffness_matrix(), None


_SPRING_PATTERN = np.array([[1.0, -1.0], [-1.0, 1.0]])
_LAYER_PATTERNS = {  # on (a1, a2, b1, b2), per unit k L
    "consistent": np.array([[2.0, 1.0, -2.0, -1.0], [1.0, 2.0, -1.0, -2.0], [-2.0, -1.0, 2.0, 1.0], [-1.0, -2.0, 1.0, 2.0]]) / 6.0,
    "lumped": np.array([[1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0], [-1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]]) / 2.0,
}
LayerForm = Literal["consistent", "lumped"]
#: The forms of an :class:`ElasticLayer`.
LAYER_FORMS: tuple[str, ...] = tuple(_LAYER_PATTERNS)


@dataclass(frozen=True)
class TranslationalSpring(_TwoNodeSpring):
    """Spring between the deflections of two nodes; ``stiffness`` in N/m."""

    _component = 0


@dataclass(frozen=True)
class RotationalSpring(_TwoNodeSpring):
    """Spring between the rotations of two nodes; ``stiffness`` in N m/rad."""

    _component = 1


@dataclass(frozen=True)
class ElasticLayer:
    """A distributed translational interface between two parallel beam elements.

    Stores ``U = 1/2 int_0^L k (w_b - w_a)^2 dx`` with ``k`` the stiffness per
    unit length (N/m^2). ``form="consistent"``: the relative deflection
    interpolated linearly between the element ends, the integral exact
    (``k L / 6 [[2, 1], [1, 2]]`` on the relative deflections); ``form="lumped"``:
    the integral by the trapezoidal rule, i.e. two node-to-node springs of
    ``k L / 2`` (the row-sum lumping of the consistent matrix). Both store the
    same energy for a uniform relative motion; for a linear one ``d(x)`` the
    lumped form stores ``k L (d1^2 + d2^2) / 4`` against the consistent
    ``k L (d1^2 + d1 d2 + d2^2) / 6``, so both converge to the continuous layer
    as ``h^2``. Only deflections are linked: the two beams' sections stay free to
    rotate apart. DOF order: (w_a1, w_a2, w_b1, w_b2).
    """

    nodes_a: tuple[int, int]
    nodes_b: tuple[int, int]
    length_m: float
    stiffness_per_length_n_m2: Any
    form: LayerForm = "consistent"

    def __post_init__(self) -> None:
        if self.form not in _LAYER_PATTERNS:
            raise ValueError(f"layer form must be one of {LAYER_FORMS}, got {self.form!r}")

    def dofs(self) -> tuple[int, ...]:
        w = lambda n: node_dofs(n)[0]  # noqa: E731
        return (w(self.nodes_a[0]), w(self.nodes_a[1]), w(self.nodes_b[0]), w(self.nodes_b[1]))

    def stiffness_matrix(self) -> np.ndarray | ca.SX:
        k, pattern = self.stiffness_per_length_n_m2, _LAYER_PATTERNS[self.form]
        if _is_symbolic(k) or _is_symbolic(self.length_m):
            return (k * self.length_m) * ca.DM(pattern)
        return float(k) * self.length_m * pattern

    def matrices(self) -> tuple[np.ndarray | ca.SX, None]:
        return self.stiffness_matrix(), None


@dataclass(frozen=True)
class RotationalLayer(ElasticLayer):
    """A distributed rotational interface between two parallel beam elements.

    Stores ``U = 1/2 int_0^L k_r (theta_b - theta_a)^2 dx`` with ``k_r`` in
    N m/rad per metre, the relative rotation interpolated linearly. DOF order:
    (theta_a1, theta_a2, theta_b1, theta_b2).
    """

    def dofs(self) -> tuple[int, ...]:
        t = lambda n: node_dofs(n)[1]  # noqa: E731
        return (t(self.nodes_a[0]), t(self.nodes_a[1]), t(self.nodes_b[0]), t(self.nodes_b[1]))
