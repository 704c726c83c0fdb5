"""The exact model's nodes and members: spans cut at bodies, then into equal members.

No approximation is made here: a node is only where members meet, every member
is an exact uniform beam (its dynamic stiffness is exact), so the subdivision
changes nothing but round-off. It is chosen per frequency band by
:func:`~rotor_id.reference.dynamic_stiffness.subdivisions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description import POSITION_TOLERANCE_M, ReferenceRotor, RigidBody, Span
from .dynamic_stiffness import member_dynamic_stiffness, subdivisions

__all__ = ["Piece", "Discretisation", "discretise"]


@dataclass(frozen=True, eq=False)
class Piece:
    """Equal members of one span between two cuts.

    ``dofs`` has shape (n_members, 2 n_u): the global DOFs of each member's ends,
    left (w_s, psi_s[, w_c, psi_c]) then right.
    """

    span: Span
    x_start_m: float
    member_length_m: float
    n_members: int
    dofs: np.ndarray

    @property
    def x_end_m(self) -> float:
        return self.x_start_m + self.n_members * self.member_length_m


@dataclass(frozen=True, eq=False)
class Discretisation:
    """Nodes, DOFs and members of a :class:`ReferenceRotor`, valid up to ``omega_max_rad_s``.

    Global DOFs per node: shaft (w, psi), then core (w, psi) where a core beam
    ends or passes. :meth:`matrix` returns the *scaled* dynamic stiffness
    ``Dt = (l^3/EI) G D G`` (``G = diag(1, 1/l)`` per node and beam, ``l`` and
    ``EI`` global scales): congruent to the physical ``D``, so it has the same
    inertia (the Wittrick-Williams count) and the same null vectors up to ``G``.
    """

    rotor: ReferenceRotor
    omega_max_rad_s: float
    node_x_m: np.ndarray
    shaft_dofs: np.ndarray  # (n_nodes, 2)
    core_dofs: np.ndarray  # (n_nodes, 2), -1 where no core
    pieces: tuple[Piece, ...]
    body_dofs: tuple[tuple[RigidBody, tuple[int, int]], ...]
    length_scale_m: float
    stiffness_scale_n_m2: float

    @property
    def n_dof(self) -> int:
        return int(max(self.shaft_dofs.max(), self.core_dofs.max()) + 1)

    @property
    def half_bandwidth(self) -> int:
        """Largest |i - j| of a nonzero entry of :meth:`matrix` (members join neighbouring nodes only)."""
        widths = [int((p.dofs.max(axis=1) - p.dofs.min(axis=1)).max()) for p in self.pieces]
        widths += [abs(iw - ip) for _, (iw, ip) in self.body_dofs]
        return max(widths)

    def physical_factor(self) -> np.ndarray:
        """``G`` per global DOF: 1 for deflections, 1/l for rotations (u_physical = G u_scaled)."""
        g = np.ones(self.n_dof)
        g[self.shaft_dofs[:, 1]] = 1.0 / self.length_scale_m
        cored = self.core_dofs[:, 1] >= 0
        g[self.core_dofs[cored, 1]] = 1.0 / self.length_scale_m
        return g

    def matrix(self, omega_rad_s: float) -> np.ndarray:
        """Scaled global dynamic stiffness at ``omega_rad_s``, symmetric, shape (n_dof, n_dof)."""
        if omega_rad_s > self.omega_max_rad_s * (1.0 + 1e-12):
            raise ValueError(f"omega {omega_rad_s!r} rad/s above the band {self.omega_max_rad_s!r} this subdivision is valid for")
        lg, eig = self.length_scale_m, self.stiffness_scale_n_m2
        d = np.zeros((self.n_dof, self.n_dof))
        for p in self.pieces:
            lp = p.member_length_m
            dz = member_dynamic_stiffness(p.span, lp, omega_rad_s)
            nb = dz.shape[0] // 4
            r = np.array([1.0, lp / lg] * (2 * nb))
            factor = p.span.shaft.bending_stiffness_n_m2 / eig * (lg / lp) ** 3
            block = factor * (r[:, None] * dz * r[None, :])
            idx = p.dofs
            np.add.at(d, (idx[:, :, None], idx[:, None, :]), block[None, :, :])
        w2 = omega_rad_s * omega_rad_s
        for body, (iw, ip) in self.body_dofs:
            m, e = body.mass_kg, body.offset_m
            mb = np.array([[m, m * e / lg], [m * e / lg, (m * e * e + body.diametral_inertia_kg_m2) / lg**2]])
            d[np.ix_([iw, ip], [iw, ip])] -= w2 * lg**3 / eig * mb
        return d


def _cuts(rotor: ReferenceRotor, span: Span, extra_m: tuple[float, ...]) -> list[float]:
    xs = {span.x_start_m, span.x_end_m}
    for x in [b.x_m for b in rotor.bodies] + list(extra_m):
        if span.x_start_m + POSITION_TOLERANCE_M < x < span.x_end_m - POSITION_TOLERANCE_M:
            xs.add(float(x))
    return sorted(xs)


def discretise(rotor: ReferenceRotor, omega_max_rad_s: float, *, extra_cuts_m: tuple[float, ...] = (), refine: int = 1) -> Discretisation:
    """Cut the spans at bodies (and ``extra_cuts_m``), subdivide each piece for ``omega_max_rad_s``.

    ``refine`` multiplies every piece's member count (for the subdivision-invariance test).
    """
    raw = []  # (span, x0, x1, n)
    for span in rotor.spans:
        cuts = _cuts(rotor, span, extra_cuts_m)
        for a, b in zip(cuts[:-1], cuts[1:]):
            raw.append((span, a, b, refine * subdivisions(span, b - a, omega_max_rad_s)))
    node_x: list[float] = [raw[0][1]]
    has_core: list[bool] = [raw[0][0].core is not None]
    member_nodes = []
    for span, a, b, n in raw:
        first = len(node_x) - 1
        has_core[first] = has_core[first] or span.core is not None
        for j in range(1, n + 1):
            node_x.append(a + (b - a) * j / n)
            has_core.append(span.core is not None)
        member_nodes.append(np.arange(first, first + n + 1))
    n_nodes = len(node_x)
    shaft = np.zeros((n_nodes, 2), dtype=int)
    core = -np.ones((n_nodes, 2), dtype=int)
    k = 0
    for i in range(n_nodes):
        shaft[i] = (k, k + 1)
        k += 2
        if has_core[i]:
            core[i] = (k, k + 1)
            k += 2
    pieces = []
    for (span, a, b, n), nodes in zip(raw, member_nodes):
        def end(i: int) -> list[int]:
            return list(shaft[i]) + (list(core[i]) if span.core is not None else [])
        dofs = np.array([end(nodes[j]) + end(nodes[j + 1]) for j in range(n)])
        pieces.append(Piece(span=span, x_start_m=a, member_length_m=(b - a) / n, n_members=n, dofs=dofs))
    node_arr = np.array(node_x)
    bodies = []
    for body in rotor.bodies:
        i = int(np.argmin(np.abs(node_arr - body.x_m)))
        dofs = shaft[i] if body.beam == "shaft" else core[i]
        bodies.append((body, (int(dofs[0]), int(dofs[1]))))
    lengths = [p.member_length_m for p in pieces]
    return Discretisation(
        rotor=rotor,
        omega_max_rad_s=float(omega_max_rad_s),
        node_x_m=node_arr,
        shaft_dofs=shaft,
        core_dofs=core,
        pieces=tuple(pieces),
        body_dofs=tuple(bodies),
        length_scale_m=float(np.median(lengths)),
        stiffness_scale_n_m2=float(max(s.shaft.bending_stiffness_n_m2 for s in rotor.spans)),
    )
